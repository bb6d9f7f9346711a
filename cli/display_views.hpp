#pragma once
// What the progressive display shows, as images of the W x H output: the scan-out of a level
// interpolated to full resolution, the localization map, a heat map of shaded samples, and
// the error against a master. The window (and `hab inspect --view`) shows these.
#include <optional>
#include <string>
#include <vector>

#include "hw_model/image.hpp"
#include "hw_model/pyramid_snapshot.hpp"

namespace hab {

enum class ViewMode { scanout, level, flags, samples, error, geometry };
ViewMode parse_view_mode(const std::string& name);  // throws std::invalid_argument listing the modes
const char* to_string(ViewMode mode);

// Level l's reconstructed values, interpolated bilinearly (the predictor's hat basis, applied
// through every finer level) to each pixel of the W x H image.
Image interpolate_level(const LevelSnapshot& level, int width, int height);

// The finest level whose every point is reconstructed (a level is complete once all its new
// points have a flag other than BASE, or it is level 0): what the scan-out shows.
int finest_complete_level(const PyramidSnapshot& snapshot);

// The image of one mode. `level` picks the level of ViewMode::level; `master` is needed by
// ViewMode::error (std::invalid_argument otherwise, or when its size differs).
Image view_image(const PyramidSnapshot& snapshot, int width, int height, ViewMode mode, int level,
                 const std::optional<Image>& master);

// What a view's colours mean, for the window's overlay: a heading and one entry per colour
// (none for the radiance views, scanout and level). The flags view's entries carry each
// flag's share of the W x H pixels.
struct LegendEntry {
    Rgb colour;
    std::string label;
};
struct ViewLegend {
    std::string heading;
    std::vector<LegendEntry> entries;
};
ViewLegend view_legend(const PyramidSnapshot& snapshot, int width, int height, ViewMode mode);

}  // namespace hab

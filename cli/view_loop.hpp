#pragma once
// The interactive loop of the display window, shared by `hab view` and `hab sim --view`.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/display_views.hpp"
#include "cli/display_window.hpp"

namespace hab::cli {

struct ViewLoopOptions {
    ViewMode mode = ViewMode::scanout;  // the first view
    int level = 0;                      // of the level view
    double exposure = 1.0;
    uint64_t frames = 0;  // close after this many frames (0: when the window is closed)
    std::string title;    // what the run was: the window's title and the overlay's first line
    bool overlay = true;  // the overlay is shown at first
};

// Keys: 1 scan-out, 2 one level (Up/Down or +/- choose it), 3 localization map, 4 shaded
// samples, 5 error against the master (when there is one), 6 the Z pyramid (when the run had
// the geometry criterion), E/D exposure up/down, H the overlay on/off, Q or Escape close.
// The overlay says which view, level and pass is shown, what its colours mean and the keys.
// Prints "frame N: <view> view, level L" when a view first appears (and the overlay's lines,
// "  overlay: …", while it is shown). Runs until the window closes or `frames` frames were
// presented; returns the exit code.
int show_views(DisplayWindow& window, const PyramidSnapshot& snapshot, int width, int height,
               const std::optional<Image>& master, const ViewLoopOptions& options);

// The overlay's lines for one state of the loop (what show_views draws).
std::vector<OverlayLine> view_overlay_lines(const PyramidSnapshot& snapshot, int width, int height, bool has_master,
                                            ViewMode mode, int level, double exposure, const std::string& title);

// The largest whole scale that fits the image into 1024x768 screen pixels (at least 1).
int default_view_scale(int width, int height);

// Prints every message the validation layer recorded (HAB_VULKAN_VALIDATION=1); nonzero when
// there were any.
int validation_outcome(const DisplayWindow& window);

}  // namespace hab::cli

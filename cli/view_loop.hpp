#pragma once
// The interactive loop of the display window, shared by `hab view` and `hab sim --view`.
#include <cstdint>
#include <optional>
#include <string>

#include "cli/display_views.hpp"
#include "cli/display_window.hpp"

namespace hab::cli {

// Keys: 1 scan-out, 2 one level (Up/Down or +/- choose it), 3 localization map, 4 shaded
// samples, 5 error against the master (when there is one), 6 the Z pyramid (when the run had
// the geometry criterion), E/D exposure up/down, Q or Escape
// close. Prints "frame N: <view> view, level L" when a view first appears. Runs until the
// window closes or `frames` frames (0: no limit) were presented; returns the exit code.
int show_views(DisplayWindow& window, const PyramidSnapshot& snapshot, int width, int height,
               const std::optional<Image>& master, ViewMode mode, int level, double exposure, uint64_t frames,
               const std::string& title);

// The largest whole scale that fits the image into 1024x768 screen pixels (at least 1).
int default_view_scale(int width, int height);

// Prints every message the validation layer recorded (HAB_VULKAN_VALIDATION=1); nonzero when
// there were any.
int validation_outcome(const DisplayWindow& window);

}  // namespace hab::cli

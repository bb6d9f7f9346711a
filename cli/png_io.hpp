#pragma once
// Quick looks: 8-bit sRGB PNG files (through stb_image_write, Debian's libstb) of a linear
// image and of the localization map, written atomically like the EXR files.
#include <string>
#include <vector>

#include "hw_model/golden_model.hpp"
#include "hw_model/image.hpp"

namespace hab {

// Tone mapping: each linear channel is multiplied by `exposure`, clamped to [0, 1] and
// encoded with the sRGB transfer curve. NaN becomes 0. Throws std::runtime_error naming the
// path on failure, leaving no file.
void write_png_tonemapped(const std::string& path, const Image& image, double exposure = 1.0);

// The same tone mapping as a display-referred image (each value a multiple of 1/255).
Image tonemapped(const Image& image, double exposure = 1.0);

// Display-referred values (a false-colour map): each channel clamped to [0, 1] and written as
// it is, with no transfer curve.
void write_png_display(const std::string& path, const Image& image);

// One colour per flag, as in the paper's figure 5: HIERARCHICAL green, LOCAL yellow,
// FAILSAFE red; BASE white and INTERPOLATED blue (the paper shows neither).
// The paper's figure 5 colours by flag (green HIERARCHICAL, yellow LOCAL, red FAILSAFE, blue
// INTERPOLATED, white BASE), and magenta for a point localized by the geometry criterion.
Rgb localization_colour(PointFlag flag, uint32_t reasons = 0);

// The flags of the unpadded W x H part of a reconstruction as a PNG in those colours.
void write_localization_png(const std::string& path, const Reconstruction& reconstruction);

}  // namespace hab

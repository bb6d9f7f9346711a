#pragma once
// A W x H image of float RGB, row-major, pixel (x, y) at index y * width + x.
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "hw_model/color.hpp"

namespace hab {

struct Image {
    int width = 0;
    int height = 0;
    std::vector<Rgb> pixels;

    Image() = default;
    Image(int w, int h) : width(w), height(h), pixels(static_cast<size_t>(w) * static_cast<size_t>(h)) {}

    Rgb& at(int x, int y) { return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)]; }
    const Rgb& at(int x, int y) const {
        return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)];
    }
    friend bool operator==(const Image&, const Image&) = default;
};

// Root mean square error over all pixels and channels (ALGORITHM.md §6). Throws when the
// sizes differ.
double rmse(const Image& image, const Image& reference);

// The same, restricted to the pixel rectangle [x0, x1) x [y0, y1).
double rmse_in_rect(const Image& image, const Image& reference, int x0, int y0, int x1, int y1);

}  // namespace hab

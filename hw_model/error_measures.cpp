#include "hw_model/error_measures.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hab {

double srgb_encoded(double linear) {
    if (!(linear > 0.0)) return 0.0;
    const double v = std::min(linear, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

Image display_image(const Image& linear) {
    Image out(linear.width, linear.height);
    for (size_t k = 0; k < linear.pixels.size(); ++k) {
        for (int c = 0; c < kChannels; ++c) out.pixels[k][c] = static_cast<float>(srgb_encoded(linear.pixels[k][c]));
    }
    return out;
}

ErrorMeasures error_measures(const Image& image, const Image& master, const std::vector<uint8_t>& emitters) {
    if (image.width != master.width || image.height != master.height) {
        throw std::invalid_argument("error measures: the image is " + std::to_string(image.width) + "x" +
                                    std::to_string(image.height) + " but the master " + std::to_string(master.width) +
                                    "x" + std::to_string(master.height));
    }
    if (!emitters.empty() && emitters.size() != image.pixels.size()) {
        throw std::invalid_argument("error measures: the emitter mask is not the image's size");
    }
    double display = 0.0, relative = 0.0, kept = 0.0;
    uint64_t kept_pixels = 0;
    ErrorMeasures m;
    for (size_t k = 0; k < image.pixels.size(); ++k) {
        const bool emitter = !emitters.empty() && emitters[k] != 0;
        double pixel_squared = 0.0;
        for (int c = 0; c < kChannels; ++c) {
            const double l = image.pixels[k][c], r = master.pixels[k][c];
            const double d = l - r;
            pixel_squared += d * d;
            relative += d * d / (r * r + 0.01);
            const double dd = srgb_encoded(l) - srgb_encoded(r);
            display += dd * dd;
        }
        if (emitter) {
            ++m.emitter_pixels;
        } else {
            kept += pixel_squared;
            ++kept_pixels;
        }
    }
    const double entries = static_cast<double>(image.pixels.size()) * kChannels;
    m.rmse = rmse(image, master);  // the one definition (§6)
    m.display_rmse = std::sqrt(display / entries);
    m.relmse = relative / entries;
    if (m.emitter_pixels == 0) {
        m.rmse_without_emitters = m.rmse;
    } else {
        m.rmse_without_emitters = kept_pixels > 0 ? std::sqrt(kept / (static_cast<double>(kept_pixels) * kChannels)) : 0.0;
    }
    return m;
}

}  // namespace hab

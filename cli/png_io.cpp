#include "cli/png_io.hpp"

#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <stdexcept>

#include "cli/exr_io.hpp"
#include "cli/interrupt.hpp"

namespace hab {
namespace {

uint8_t srgb_byte(double linear) {
    if (!(linear > 0.0)) return 0;  // also NaN
    const double v = std::min(linear, 1.0);
    const double encoded = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    return static_cast<uint8_t>(std::lround(encoded * 255.0));
}

void write_rgb8(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb) {
    const std::string temporary = temporary_path_for(path);
    const PendingTemporaryFile pending(temporary);
    // Encoded in memory, then written and checked here: stbi_write_png ignores write errors.
    std::string png;
    const auto append = [](void* context, void* data, int size) {
        static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<size_t>(size));
    };
    bool written = stbi_write_png_to_func(append, &png, width, height, 3, rgb.data(), width * 3) != 0;
    std::string problem;
    if (written) {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        out.write(png.data(), static_cast<std::streamsize>(png.size()));
        try {
            close_checked(out, temporary);
        } catch (const std::runtime_error& error) {
            written = false;
            problem = std::string(": ") + error.what();
        }
    }
    if (!written) {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        throw std::runtime_error("cannot write PNG '" + path + "'" + problem);
    }
    std::error_code error;
    std::filesystem::rename(temporary, path, error);
    if (error) {
        std::filesystem::remove(temporary, error);
        throw std::runtime_error("cannot write PNG '" + path + "': " + error.message());
    }
}

}  // namespace

Image tonemapped(const Image& image, double exposure) {
    Image out(image.width, image.height);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
        for (int c = 0; c < kChannels; ++c) out.pixels[i][c] = static_cast<float>(srgb_byte(exposure * image.pixels[i][c])) / 255.0f;
    }
    return out;
}

void write_png_tonemapped(const std::string& path, const Image& image, double exposure) {
    write_png_display(path, tonemapped(image, exposure));
}

Rgb localization_colour(PointFlag flag, uint32_t reasons) {
    const bool localized = flag == PointFlag::local || flag == PointFlag::failsafe;
    if (localized && (reasons & reason_geometry) != 0) return Rgb{{0.85f, 0.2f, 0.85f}};
    if (!localized && (reasons & kSurfacePredictedMark) != 0) return Rgb{{0.0f, 0.6f, 0.6f}};  // criterion 4 fired
    switch (flag) {
        case PointFlag::hierarchical: return Rgb{{0.0f, 0.8f, 0.0f}};
        case PointFlag::local: return Rgb{{1.0f, 0.9f, 0.0f}};
        case PointFlag::failsafe: return Rgb{{0.9f, 0.0f, 0.0f}};
        case PointFlag::interpolated: return Rgb{{0.2f, 0.3f, 0.9f}};
        case PointFlag::base: break;
    }
    return Rgb{{1.0f, 1.0f, 1.0f}};
}

void write_png_display(const std::string& path, const Image& image) {
    std::vector<uint8_t> rgb(image.pixels.size() * 3);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
        for (int c = 0; c < kChannels; ++c) {
            const float v = image.pixels[i][c];
            rgb[3 * i + static_cast<size_t>(c)] = static_cast<uint8_t>(v > 0.0f ? std::lround(std::min(v, 1.0f) * 255.0f) : 0);
        }
    }
    write_rgb8(path, image.width, image.height, rgb);
}

void write_localization_png(const std::string& path, const Reconstruction& r) {
    Image map(r.lattice.width(), r.lattice.height());
    for (int y = 0; y < map.height; ++y) {
        for (int x = 0; x < map.width; ++x) {
            const size_t i = r.lattice.padded_index({x, y});
            map.at(x, y) = localization_colour(r.flags[i], r.reasons[i]);
        }
    }
    write_png_display(path, map);
}

}  // namespace hab

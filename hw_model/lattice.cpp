#include "hw_model/lattice.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace hab {

int padded_extent(int extent, int levels) {
    const int64_t tile = int64_t{1} << levels;
    const int64_t padded = (static_cast<int64_t>(extent) - 1 + tile - 1) / tile * tile + 1;
    if (padded > std::numeric_limits<int32_t>::max() / 2) {
        throw std::invalid_argument("image extent " + std::to_string(extent) + " padded to tiles of " +
                                    std::to_string(tile) + " pixels is too large");
    }
    return static_cast<int>(padded);
}

Lattice::Lattice(int width, int height, int levels) : width_(width), height_(height), m_(levels) {
    if (width < 1 || height < 1) {
        throw std::invalid_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                                    " is empty: width and height must be at least 1");
    }
    if (levels < 0 || levels > kMaxLevels) {
        throw std::invalid_argument("hierarchy depth m = " + std::to_string(levels) + " is outside [0, " +
                                    std::to_string(kMaxLevels) + "]");
    }
    padded_width_ = padded_extent(width, levels);
    padded_height_ = padded_extent(height, levels);
}

int64_t Lattice::points(int level) const {
    return static_cast<int64_t>(level_width(level)) * static_cast<int64_t>(level_height(level));
}

bool Lattice::in_lattice(Pixel p, int level) const {
    const int s = stride(level);
    return contains(p) && p.x % s == 0 && p.y % s == 0;
}

void Lattice::throw_outside(Pixel p) {
    throw std::out_of_range("pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                            ") is outside the padded image");
}

void Lattice::throw_no_neighbours() { throw std::logic_error("a point of Δ_0 has no neighbours"); }

std::vector<Pixel> Lattice::lattice_points(int level) const {
    std::vector<Pixel> out;
    out.reserve(static_cast<size_t>(points(level)));
    const int s = stride(level);
    for (int y = 0; y < padded_height_; y += s) {
        for (int x = 0; x < padded_width_; x += s) out.push_back({x, y});
    }
    return out;
}

std::vector<Pixel> Lattice::new_points(int level) const {
    if (level == 0) return lattice_points(0);
    std::vector<Pixel> out;
    const int s = stride(level);
    const int coarse = 2 * s;
    for (int y = 0; y < padded_height_; y += s) {
        for (int x = 0; x < padded_width_; x += s) {
            if (x % coarse != 0 || y % coarse != 0) out.push_back({x, y});
        }
    }
    return out;
}


}  // namespace hab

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

int Lattice::stride(int level) const { return 1 << (m_ - level); }

int Lattice::level_width(int level) const { return (padded_width_ - 1) / stride(level) + 1; }

int Lattice::level_height(int level) const { return (padded_height_ - 1) / stride(level) + 1; }

int64_t Lattice::points(int level) const {
    return static_cast<int64_t>(level_width(level)) * static_cast<int64_t>(level_height(level));
}

bool Lattice::in_lattice(Pixel p, int level) const {
    const int s = stride(level);
    return contains(p) && p.x % s == 0 && p.y % s == 0;
}

int Lattice::level_of(Pixel p) const {
    for (int l = 0; l <= m_; ++l) {
        if (in_lattice(p, l)) return l;
    }
    throw std::out_of_range("pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                            ") is outside the padded image");
}

size_t Lattice::level_index(Pixel p, int level) const {
    const int s = stride(level);
    return static_cast<size_t>(p.y / s) * static_cast<size_t>(level_width(level)) + static_cast<size_t>(p.x / s);
}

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

Neighbours Lattice::neighbours(Pixel p) const {
    const int l = level_of(p);
    if (l == 0) throw std::logic_error("a point of Δ_0 has no neighbours");
    const int s = stride(l);
    const bool a_odd = (p.x / s) % 2 == 1;
    const bool b_odd = (p.y / s) % 2 == 1;
    Neighbours n;
    if (a_odd && !b_odd) {
        n.count = 2;
        n.q[0] = {p.x - s, p.y};
        n.q[1] = {p.x + s, p.y};
    } else if (!a_odd && b_odd) {
        n.count = 2;
        n.q[0] = {p.x, p.y - s};
        n.q[1] = {p.x, p.y + s};
    } else {
        n.count = 4;
        n.q[0] = {p.x - s, p.y - s};
        n.q[1] = {p.x + s, p.y - s};
        n.q[2] = {p.x - s, p.y + s};
        n.q[3] = {p.x + s, p.y + s};
    }
    return n;
}

}  // namespace hab

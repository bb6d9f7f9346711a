#pragma once
// The padded image and its nested lattices Λ_0 ⊂ … ⊂ Λ_m (ALGORITHM.md §1).
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hab {

struct Pixel {
    int32_t x = 0;
    int32_t y = 0;
    friend constexpr bool operator==(const Pixel&, const Pixel&) = default;
};

// The neighbours q_1 … q_k of a new point, in the canonical order of ALGORITHM.md §1.
struct Neighbours {
    int count = 0;  // k: 2 for an edge point, 4 for a cell centre
    Pixel q[4];
};

class Lattice {
public:
    static constexpr int kMaxLevels = 24;

    // Throws std::invalid_argument for a size below 1x1 or m outside [0, kMaxLevels].
    Lattice(int width, int height, int levels);

    int width() const { return width_; }    // W, the image the user asked for
    int height() const { return height_; }  // H
    int levels() const { return m_; }       // m
    int padded_width() const { return padded_width_; }    // W'
    int padded_height() const { return padded_height_; }  // H'

    int stride(int level) const { return 1 << (m_ - level); }  // s_l = 2^(m-l)
    int level_width(int level) const { return ((padded_width_ - 1) >> (m_ - level)) + 1; }    // points of Λ_l per row
    int level_height(int level) const { return ((padded_height_ - 1) >> (m_ - level)) + 1; }  // rows of Λ_l
    int64_t points(int level) const;    // P_l = |Λ_l|
    int64_t padded_pixels() const { return points(m_); }

    bool contains(Pixel p) const { return p.x >= 0 && p.y >= 0 && p.x < padded_width_ && p.y < padded_height_; }
    bool in_lattice(Pixel p, int level) const;
    // The l with p ∈ Δ_l: p ∈ Λ_l iff 2^(m-l) divides x and y, so l = m − min(m, trailing zeros
    // of x | y). Throws std::out_of_range outside the padded image.
    int level_of(Pixel p) const {
        if (!contains(p)) throw_outside(p);
        const auto bits = static_cast<uint32_t>(p.x | p.y);
        if (bits == 0) return 0;
        const int zeros = std::countr_zero(bits);
        return zeros >= m_ ? 0 : m_ - zeros;
    }

    std::vector<Pixel> lattice_points(int level) const;  // Λ_l in raster order
    std::vector<Pixel> new_points(int level) const;      // Δ_l in raster order
    // For p ∈ Δ_l, l >= 1 (std::logic_error for l = 0): the two neighbours along the odd
    // coordinate of an edge point, the four corners of a cell centre.
    Neighbours neighbours(Pixel p) const {
        const int l = level_of(p);
        if (l == 0) throw_no_neighbours();
        const int shift = m_ - l;
        const int s = 1 << shift;
        const bool a_odd = ((p.x >> shift) & 1) != 0;
        const bool b_odd = ((p.y >> shift) & 1) != 0;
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

    // Index of p in the padded image, and of p ∈ Λ_l inside level l's own raster.
    size_t padded_index(Pixel p) const {
        return static_cast<size_t>(p.y) * static_cast<size_t>(padded_width_) + static_cast<size_t>(p.x);
    }
    size_t level_index(Pixel p, int level) const {
        const int shift = m_ - level;
        return static_cast<size_t>(p.y >> shift) * static_cast<size_t>(level_width(level)) +
               static_cast<size_t>(p.x >> shift);
    }

private:
    [[noreturn]] static void throw_outside(Pixel p);
    [[noreturn]] static void throw_no_neighbours();
    int width_, height_, m_, padded_width_, padded_height_;
};

// W' = ceil((W-1) / 2^m) * 2^m + 1 (ALGORITHM.md §1).
int padded_extent(int extent, int levels);

}  // namespace hab

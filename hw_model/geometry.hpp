#pragma once
// The geometry of ALGORITHM.md §9: per-pixel aggregates of the primary passes and the min/max
// Z pyramid over each lattice point's support, built bottom-up as a hierarchical Z-buffer
// would. Everything here is float (the Z-buffer's format) whatever the golden model's
// arithmetic, so the fp64 and fp32 paths and the controller see the same geometry.
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/renderer.hpp"

namespace hab {

using Vec3 = std::array<float, 3>;

// One pixel's N_g primary hits (§9, "per pixel").
struct PixelGeometry {
    float zmin = 0.0f;  // over its samples (+inf when one hit nothing)
    float zmax = 0.0f;
    float iz = 0.0f;    // mean of 1/z, 0 for a sample that hit nothing
    Vec3 normal{};      // n̄: the normalized sum of its hits' normals (0 when none hit)
    int32_t id = kNoObject;  // the common object of its samples, or kMixedObject
    Rgb albedo{};       // ρ̄: mean over its samples
    Rgb emission{};     // L̄e: mean over its samples
    uint32_t samples = 0;           // N_g
    uint32_t emitter_samples = 0;   // samples whose hit emits (Le > 0)

    bool only_emitters() const { return samples > 0 && emitter_samples == samples; }
};

// The aggregate Z_l(p) over the support S_l(p) = [x - s_l, x + s_l] x [y - s_l, y + s_l] of a
// lattice point (clipped to the padded image).
struct ZAggregate {
    float izmin = 0.0f;  // min over the support's samples of 1/z (= 1/zmax; 0 where one hit nothing)
    float izmax = 0.0f;  // max (= 1/zmin)
    // Σ of n̄ over its pixels that hit something on level m; above, the sum of the four
    // children's sums (pixels on the edges they share count more than once): only its
    // direction, the normal cone's axis, is used.
    Vec3 nsum{};
    // A lower bound of n̄ · normalize(nsum) over those pixels: exact on level m (its 3x3
    // pixels), a conservative bound above (the normal-cone merge of combine_z_children);
    // 1 when no pixel hit anything.
    float nmin = 1.0f;
    int32_t id = kNoObject;  // one object for the whole support, or kMixedObject

    friend bool operator==(const ZAggregate&, const ZAggregate&) = default;
};

// §9 per pixel, its samples added in sample order (float sums).
struct PixelGeometryAccumulator {
    uint32_t count = 0;
    uint32_t emitter_samples = 0;
    int32_t id = kNoObject;
    float zmin = std::numeric_limits<float>::infinity();
    float zmax = 0.0f;
    float iz_sum = 0.0f;
    Vec3 normal_sum{};
    Rgb albedo_sum{}, emission_sum{};

    void add(const PrimarySample& sample);
    PixelGeometry finish() const;
};
PixelGeometry pixel_geometry(const PrimarySample* samples, uint32_t count);

// The common id of two aggregates: equal ids stay, anything else (an object beside another, or
// beside nothing) is kMixedObject.
inline int32_t merged_id(int32_t a, int32_t b) { return a == b ? a : kMixedObject; }

Vec3 normalized(const Vec3& v);  // v / |v|, or 0 for the zero vector
inline float dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Z_m(p): the aggregate of the pixels of S_m(p), exact (pixels in raster order).
ZAggregate aggregate_pixels(const PixelGeometry* const* pixels, int count);
// Z_l(p), l < m: the four Z_(l+1) at (x ± s_l/2, y ± s_l/2) inside the padded image (two on an
// image one pixel high or wide), in raster order: exact min/max/id (the children cover S_l(p)
// exactly), nmin the normal-cone bound.
ZAggregate combine_z_children(const ZAggregate* const* children, int count);

// The Z pyramid: Z_l(p) for the points criterion 4 decides, p ∈ Δ_l, l >= 1 (whose children,
// cell centres of Δ_(l+1), are all Z_l needs), in level raster order (Lattice::level_index);
// the old points' entries and level 0 stay empty.
struct ZPyramid {
    std::vector<std::vector<ZAggregate>> levels;
    const ZAggregate& at(const Lattice& lattice, Pixel p, int level) const {
        return levels[static_cast<size_t>(level)][lattice.level_index(p, level)];
    }
};

// Built bottom-up from the per-pixel aggregates (padded raster order).
ZPyramid build_z_pyramid(const Lattice& lattice, const std::vector<PixelGeometry>& pixels);
// One aggregate Z_l(p), p ∈ Δ_l: from the pixels on level m, from Z_(l+1) of its children above.
ZAggregate z_aggregate(const Lattice& lattice, const std::vector<PixelGeometry>& pixels, const ZPyramid& z, Pixel p,
                       int level);

// The lattice points of level l + 1 whose aggregates make Z_l(p) (combine_z_children's inputs).
int z_children(const Lattice& lattice, Pixel p, int level, Pixel out[4]);
// The up-to-four corner pixels of the clipped support S_l(p) (repeated where it is clipped to
// one row or column), for criterion 4 (d).
void support_corners(const Lattice& lattice, Pixel p, int level, Pixel out[4]);

// The primary passes: samples [0, n_g) over the whole padded image (level m), per pixel.
std::vector<PixelGeometry> render_primary_passes(Renderer& renderer, const Lattice& lattice, uint32_t n_g,
                                                 SampleStream stream = SampleStream::shared);

// hab's extension (docs/design.md, "Emitter edges"): p's primary samples are not all emitters
// and some primary sample of its 3x3 pixels (clipped to the padded image) hit an emitter.
bool is_emitter_edge(const Lattice& lattice, const std::vector<PixelGeometry>& pixels, Pixel p);
// Those pixels, in raster order.
std::vector<Pixel> emitter_edge_pixels(const Lattice& lattice, const std::vector<PixelGeometry>& pixels);

// The count n of an emitter-edge pixel's output from its own samples where it is estimated,
// not predicted: N_0 on level 0 (BASE), else its level's localized count max(N_l, N_fail)
// (LOCAL, FAILSAFE). The golden model and the controller's geometry builder and refiner alike.
inline uint32_t edge_own_count(int level, uint32_t n_0, uint32_t localized_count_of_level) {
    return level == 0 ? n_0 : localized_count_of_level;
}

// Emitter edges (hab's extension, docs/design.md): per edge pixel the mean emission over N_e
// primary samples and, where its output is its own n < N_e samples, over the first n of them.
template <class Real>
struct EdgeEmission {
    struct Entry {
        RgbT<Real> all{};  // mean_Ne(Le)
        RgbT<Real> own{};  // mean_n(Le)
        bool corrects = false;  // n < N_e: the output is corrected (with_edge_emission)
    };
    std::vector<Pixel> pixels;
    std::vector<Entry> entries;
    std::vector<int32_t> slot;  // per padded pixel: its entry, or -1

    const Entry* find(size_t padded_index) const {
        return slot.empty() || slot[padded_index] < 0 ? nullptr : &entries[static_cast<size_t>(slot[padded_index])];
    }
};

// `own_count(p)`: the count n of p's output from its own samples (0: predicted).
template <class Real, class OwnCount>
EdgeEmission<Real> edge_emission(Renderer& renderer, const Lattice& lattice, const std::vector<PixelGeometry>& geometry,
                                 uint32_t n_e, OwnCount own_count) {
    EdgeEmission<Real> out;
    out.pixels = emitter_edge_pixels(lattice, geometry);
    if (out.pixels.empty()) return out;
    out.slot.assign(static_cast<size_t>(lattice.padded_pixels()), -1);
    std::vector<uint32_t> own(out.pixels.size());
    std::vector<RgbT<Real>> sum(out.pixels.size()), own_sum(out.pixels.size());
    for (size_t k = 0; k < out.pixels.size(); ++k) {
        out.slot[lattice.padded_index(out.pixels[k])] = static_cast<int32_t>(k);
        own[k] = own_count(out.pixels[k]);
    }
    constexpr size_t kMaxEntries = size_t{1} << 22;
    const auto per_batch = static_cast<uint32_t>(std::clamp<size_t>(kMaxEntries / out.pixels.size(), 1, n_e));
    PrimaryResult result;
    for (uint32_t a = 0; a < n_e; a += per_batch) {
        const uint32_t b = std::min(n_e, a + per_batch);
        renderer.primary(lattice, ShadeRequest{a, b, PixelSet::list(out.pixels), SampleStream::shared, false}, result);
        for (size_t r = 0; r < result.pixels.size(); ++r) {
            const auto k = static_cast<size_t>(out.slot[lattice.padded_index(result.pixels[r])]);
            for (uint32_t i = a; i < b; ++i) {
                const Rgb& le = result.hits[result.index(r, i)].emission;
                for (int c = 0; c < kChannels; ++c) sum[k][c] += static_cast<Real>(le[c]);
                if (i + 1 == own[k]) own_sum[k] = sum[k];
            }
        }
    }
    out.entries.resize(out.pixels.size());
    for (size_t k = 0; k < out.pixels.size(); ++k) {
        typename EdgeEmission<Real>::Entry& e = out.entries[k];
        e.corrects = own[k] > 0 && own[k] < n_e;
        for (int c = 0; c < kChannels; ++c) {
            e.all[c] = sum[k][c] / static_cast<Real>(n_e);
            if (e.corrects) e.own[c] = own_sum[k][c] / static_cast<Real>(own[k]);
        }
    }
    return out;
}

// The pixels of a W x H image whose primary hits are all emitters (1) or not (0), from
// `samples` primary samples of the shared stream: the mask of ALGORITHM.md §11's "RMSE without
// the emitters' own pixels". Empty for a scene without primary passes.
std::vector<uint8_t> emitter_pixels(Renderer& renderer, int width, int height, uint32_t samples = 16);

}  // namespace hab

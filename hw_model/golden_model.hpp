#pragma once
// The golden model: hierarchical Monte Carlo image synthesis on a 2D pyramid exactly as
// ALGORITHM.md defines it, with no timing. The cycle model and the Vulkan renderer are
// tested against it.
#include <array>
#include <cstdint>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/geometry.hpp"
#include "hw_model/image.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/localization.hpp"
#include "hw_model/renderer.hpp"

namespace hab {

// Per-point outcome of the reconstruction (ALGORITHM.md §5; figure 5 of the paper).
enum class PointFlag : uint8_t {
    base = 0,          // p ∈ Δ_0: L̂ = E_0
    hierarchical = 1,  // predictor + corrector (green)
    local = 2,         // localized, N_l >= N_fail (yellow)
    failsafe = 3,      // localized, extra samples drawn up to N_fail (red)
    interpolated = 4,  // N_l = 0: predictor only
};
inline constexpr int kPointFlagCount = 5;
const char* to_string(PointFlag flag);

struct HierarchicalParams {
    double spp = 4.0;    // N, the average budget
    double alpha = 0.3;  // α of w_l = 2^(α l)
    int levels = 4;      // m
    int n_fail = 4;      // N_fail
    RgbT<double> thresholds{{0.4, 0.3, 0.6}};  // T
    double t1_scale = 0.8;  // T1 = t1_scale * T
    double t2_scale = 2.0;  // T2 = t2_scale * T
    double radiance_bound = 1.0;  // L_max
    bool propagate_localization = false;  // N_l = 0 levels: a localized neighbour localizes p
    // ALGORITHM.md §9-§10 (both off: §5 exactly).
    bool geometry_criterion = false;  // criterion 4 from the Z pyramid
    bool demodulate = false;          // the hierarchy runs on D; L̂ = L̄e + ρ̄ · D̂
    uint32_t primary_spp = 4;         // N_g: primary passes when either is on
    double normal_threshold = 25.0;   // T_n in degrees
    double depth_threshold = 0.02;    // T_z
    // hab's extension (docs/design.md, "Surface prediction"; needs criterion 4): where criterion
    // 4 fires, predict p from its neighbours on its own surface instead of localizing it.
    bool surface_predictor = false;
    // hab's extension (docs/design.md, "Samples per level as nets"): each N_l of §3 floored to a
    // power of two, so that every level's estimate is a (0, k, 2)-net prefix of the shared stream.
    bool power_of_two_levels = false;
    // hab's extension (docs/design.md, "Emitter edges"; needs demodulation): N_e primary samples
    // for each emitter-edge pixel, whose emission term then comes from them; 0: off.
    uint32_t emitter_edge_samples = 0;
    // hab's extension of criterion 3 (docs/design.md, "Shared zeros"): criterion 3 does not fire
    // where p and its neighbours have the same number z > 0 of all-zero samples.
    bool shared_zeros = false;
    uint64_t memory_limit_bytes = 0;  // 0: this machine's physical memory

    bool primary_passes() const { return geometry_criterion || demodulate; }
};

// Throws std::invalid_argument naming the parameter and the problem.
void validate(const HierarchicalParams& params);

// The comparators' constants of these parameters (T1, T2, L_max, T_n, T_z, 1/N_g) in Real.
template <class Real>
DecisionConstants<Real> decision_constants(const HierarchicalParams& p) {
    return decision_constants<Real>(p.thresholds, p.t1_scale, p.t2_scale, p.radiance_bound, p.propagate_localization,
                                    p.normal_threshold, p.depth_threshold, p.surface_predictor ? p.primary_spp : 0u,
                                    p.shared_zeros);
}

// Throws std::invalid_argument unless `renderer` gives what `params` need (primary passes, D).
void require_renderer_supports(const Renderer& renderer, const HierarchicalParams& params);
// Throws std::invalid_argument when the budget gives level 0 no samples (N_0 = 0).
void require_level_zero_samples(const Lattice& lattice, const HierarchicalParams& params,
                                const std::vector<uint32_t>& n_per_level);

// What reconstruct_hierarchical<Real> holds in memory for `lattice`, with sample results
// bounded as it bounds them.
uint64_t reconstruction_memory_bytes(const Lattice& lattice, size_t real_size);

// Physical memory of this machine in bytes (0 when it cannot be told).
uint64_t physical_memory_bytes();

// N_l for l = 0 … m (ALGORITHM.md §3).
std::vector<uint32_t> samples_per_level(const Lattice& lattice, double spp, double alpha);
// N_l as `params` asks: §3, each floored to a power of two with power_of_two_levels.
std::vector<uint32_t> samples_per_level(const Lattice& lattice, const HierarchicalParams& params);
// The largest power of two <= n; 0 stays 0.
uint32_t power_of_two_floor(uint32_t n);

// The samples every point of level l draws in the estimation passes: max over l' >= l of
// N_l' (equals N_l whenever N_l does not grow with l, i.e. α below the lattice dimension).
std::vector<uint32_t> samples_drawn_per_level(const std::vector<uint32_t>& n_per_level);

struct Reconstruction {
    Lattice lattice;
    std::vector<uint32_t> n_per_level{};  // N_l
    Image padded{};                       // L̂ over the padded W' x H' image
    std::vector<PointFlag> flags{};       // per padded pixel
    std::vector<uint8_t> reasons{};       // LocalizationReason bits per padded pixel
    std::vector<uint32_t> samples{};      // samples shaded per padded pixel
    uint64_t shaded_samples = 0;        // all of them, padding included
    uint64_t failsafe_extra_samples = 0;  // those drawn beyond N_level(p) for localization
    Image estimate{};   // E_level(p)(p) per padded pixel (0 where N_level(p) = 0)
    Image corrector{};  // λ per padded pixel of a level >= 1 with N_l > 0 (else 0)
    // E_l, min_l and max_l of every point of Λ_l (old points too), level raster order; empty
    // for a level with N_l = 0.
    struct LevelEstimates {
        std::vector<Rgb> mean, min, max;
    };
    std::vector<LevelEstimates> level_estimates{};
    // ALGORITHM.md §9-§11 (empty, or 0, when neither switch is on).
    bool demodulated = false;
    uint64_t primary_samples = 0;          // pixels of primary passes: N_g per padded pixel
    std::vector<PixelGeometry> geometry{};   // per padded pixel, from the primary passes
    ZPyramid z_pyramid{};                    // criterion 4 on: Z_l(p) of every level
    Image reflected{};                       // demodulated: D̂ per padded pixel (what the hierarchy ran on)
    std::array<uint64_t, kGeometryParts.size()> geometry_parts{};  // points where each part of criterion 4 fired
    bool surface_predictor = false;  // the surface predictor was on
    uint64_t surface_predicted = 0;  // points criterion 4 fired on that it predicted
    uint64_t emitter_edge_pixels = 0;
    bool shared_zeros = false;          // the shared-zeros exemption was on
    uint64_t zeros_exempted = 0;        // points criterion 3 fired on that it set aside  // emitter_edge_samples on: the pixels given N_e primary samples

    Image cropped() const;  // L̂ on the W x H image
    double spp() const;     // shaded_samples / (W * H) (ALGORITHM.md §6): light samples per pixel
    double primary_spp() const;  // primary_samples / (W * H) (§11)
    std::array<uint64_t, kPointFlagCount> flag_counts() const;  // over the padded image
};

// Reconstruction in double (the reference) or float (bit-equal to an fp32 pyramid that adds
// samples in index order and divides sums by counts).
template <class Real>
Reconstruction reconstruct_hierarchical(Renderer& renderer, const Lattice& lattice, const HierarchicalParams& params);

}  // namespace hab

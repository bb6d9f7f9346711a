// The golden model (ALGORITHM.md), one function per equation (§3 here, §4-§5 in
// equations.hpp, shared with the controller). No timing, no Vulkan.
#include "hw_model/golden_model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "hw_model/equations.hpp"
#include "hw_model/localization.hpp"
#include "hw_model/sample_statistics.hpp"

namespace hab {

const char* to_string(PointFlag flag) {
    switch (flag) {
        case PointFlag::base: return "BASE";
        case PointFlag::hierarchical: return "HIERARCHICAL";
        case PointFlag::local: return "LOCAL";
        case PointFlag::failsafe: return "FAILSAFE";
        case PointFlag::interpolated: return "INTERPOLATED";
    }
    return "?";
}

namespace {

void require(bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument(message);
}

}  // namespace

void validate(const HierarchicalParams& p) {
    require(std::isfinite(p.spp) && p.spp > 0.0, "spp = " + std::to_string(p.spp) + ": must be a positive number");
    require(std::isfinite(p.alpha) && p.alpha >= 0.0,
            "alpha = " + std::to_string(p.alpha) + ": must be a non-negative number");
    require(p.levels >= 0 && p.levels <= Lattice::kMaxLevels,
            "levels = " + std::to_string(p.levels) + ": must be in [0, " + std::to_string(Lattice::kMaxLevels) + "]");
    require(p.n_fail >= 0, "n_fail = " + std::to_string(p.n_fail) + ": must be >= 0");
    require(!p.propagate_localization || p.n_fail >= 1,
            "propagate_localization needs n_fail >= 1: a propagated point must draw samples");
    for (int c = 0; c < kChannels; ++c) {
        require(!std::isnan(p.thresholds[c]) && p.thresholds[c] >= 0.0,
                "threshold of channel " + std::to_string(c) + " = " + std::to_string(p.thresholds[c]) +
                    ": must be >= 0 (inf allowed)");
    }
    require(std::isfinite(p.t1_scale) && p.t1_scale >= 0.0, "t1_scale must be a non-negative number");
    if (p.primary_passes()) {
        require(p.primary_spp >= 1, "primary-spp N_g = 0: the geometry criterion and demodulation need at least 1 "
                                    "primary pass");
    }
    require(!std::isnan(p.normal_threshold) && p.normal_threshold >= 0.0 && p.normal_threshold <= 180.0,
            "normal threshold T_n = " + std::to_string(p.normal_threshold) + ": must be 0 to 180 degrees");
    require(!std::isnan(p.depth_threshold) && p.depth_threshold >= 0.0,
            "depth threshold T_z = " + std::to_string(p.depth_threshold) + ": must be >= 0 (inf allowed)");
    require(!p.geometry_criterion || p.n_fail >= 1,
            "the geometry criterion needs n_fail >= 1: a point it localizes where N_l = 0 must draw samples");
    require(!p.surface_predictor || p.geometry_criterion,
            "the surface predictor needs the geometry criterion: it acts where criterion 4 fires");
    require(p.emitter_edge_samples == 0 || p.demodulate,
            "emitter-edge samples need demodulation: they replace the emission term L̄e of a pixel's output");
    require(std::isfinite(p.t2_scale) && p.t2_scale >= 0.0, "t2_scale must be a non-negative number");
    require(!std::isnan(p.radiance_bound) && p.radiance_bound > 0.0,
            "radiance bound L_max = " + std::to_string(p.radiance_bound) + ": must be > 0 (inf allowed)");
}

uint64_t physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES);
    const long page_size = ::sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page_size > 0 ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(page_size) : 0;
}

uint64_t reconstruction_memory_bytes(const Lattice& lattice, size_t real_size) {
    const uint64_t statistics = 4 + 9 * real_size;  // count, sum, min, max
    const uint64_t per_padded_pixel = 2 * statistics   // running and localized estimates
                                      + 3 * real_size  // L̂
                                      + 3 * 12         // padded, estimate and corrector images
                                      + 6;             // flag, reason, samples
    uint64_t level_points = 0;
    for (int l = 0; l <= lattice.levels(); ++l) level_points += static_cast<uint64_t>(lattice.points(l));
    constexpr uint64_t kShadeResultBytes = (uint64_t{1} << 22) * 16;  // one bounded ShadeResult
    return per_padded_pixel * static_cast<uint64_t>(lattice.padded_pixels()) + statistics * level_points +
           kShadeResultBytes;
}

// --- §3 Samples per level -------------------------------------------------------------

// w_l = 2^(α·l)  (§3)
double level_weight(double alpha, int level) { return std::exp2(alpha * level); }

// N_l = floor(N · (P_m / P_l) · w_l / (w_0 + … + w_m))  (§3). Evaluated as one quotient of
// products so that whole-number results stay exact.
uint32_t samples_at_level(double spp, int64_t p_m, int64_t p_l, double w_l, double w_sum) {
    const double n = std::floor((spp * static_cast<double>(p_m) * w_l) / (static_cast<double>(p_l) * w_sum));
    if (!(n < static_cast<double>(std::numeric_limits<int32_t>::max()))) {
        throw std::invalid_argument("N_l = " + std::to_string(n) + " samples at one level is beyond 2^31");
    }
    return static_cast<uint32_t>(n);
}

std::vector<uint32_t> samples_per_level(const Lattice& lattice, double spp, double alpha) {
    const int m = lattice.levels();
    double w_sum = 0.0;
    for (int l = 0; l <= m; ++l) w_sum += level_weight(alpha, l);
    std::vector<uint32_t> n(static_cast<size_t>(m) + 1);
    for (int l = 0; l <= m; ++l) {
        n[static_cast<size_t>(l)] =
            samples_at_level(spp, lattice.points(m), lattice.points(l), level_weight(alpha, l), w_sum);
    }
    return n;
}

// A prefix of 2^k samples of a (t, s)-sequence is a net; other lengths are not (§8's pitfall:
// measured in docs/results.md, "Samples per level as nets").
uint32_t power_of_two_floor(uint32_t n) { return n == 0 ? 0u : std::bit_floor(n); }

std::vector<uint32_t> samples_per_level(const Lattice& lattice, const HierarchicalParams& params) {
    std::vector<uint32_t> n = samples_per_level(lattice, params.spp, params.alpha);
    if (params.power_of_two_levels) {
        for (uint32_t& n_l : n) n_l = power_of_two_floor(n_l);
    }
    return n;
}

std::vector<uint32_t> samples_drawn_per_level(const std::vector<uint32_t>& n_per_level) {
    std::vector<uint32_t> drawn(n_per_level);
    for (size_t l = drawn.size(); l-- > 1;) drawn[l - 1] = std::max(drawn[l - 1], drawn[l]);
    return drawn;
}

namespace {

using namespace equations;

template <class Real>
using Estimate = SampleStatistics<Real>;

const Rgb& checked_finite(const Rgb& radiance, Pixel p, uint32_t sample_index) {
    if (!all_finite(radiance)) {
        throw std::runtime_error("renderer returned non-finite radiance at pixel (" + std::to_string(p.x) + ", " +
                                 std::to_string(p.y) + "), sample " + std::to_string(sample_index));
    }
    return radiance;
}

// The pyramid state of one reconstruction: running sums per point, the snapshots E_l(p) at
// each prefix count N_l, and the localized estimate at max(N_l, N_fail).
template <class Real>
class Pyramid {
public:
    Pyramid(const Lattice& lattice, const std::vector<uint32_t>& n_per_level, uint32_t n_fail, bool demodulated)
        : lattice_(lattice),
          n_(n_per_level),
          drawn_(samples_drawn_per_level(n_per_level)),
          running_(static_cast<size_t>(lattice.padded_pixels())),
          localized_(static_cast<size_t>(lattice.padded_pixels())),
          level_estimates_(n_per_level.size()) {
        for (size_t l = 0; l < n_.size(); ++l) {
            localized_count_.push_back(std::max(n_[l], n_fail));
            if (n_[l] > 0) level_estimates_[l].resize(static_cast<size_t>(lattice.points(static_cast<int>(l))));
        }
        levels_snapshot_at_.assign(static_cast<size_t>(drawn_[0]) + 1, 0u);
        for (size_t l = 0; l < n_.size(); ++l) levels_snapshot_at_[n_[l]] |= 1u << l;
        if (demodulated) {
            radiance_sum_.resize(running_.size());
            own_radiance_.resize(running_.size());
            localized_radiance_.resize(running_.size());
        }
    }

    uint32_t drawn(int level) const { return drawn_[static_cast<size_t>(level)]; }
    uint32_t localized_count(int level) const { return localized_count_[static_cast<size_t>(level)]; }
    uint32_t samples_of(Pixel p) const { return running_[lattice_.padded_index(p)].count; }

    // Adds the next sample of p, taking the snapshots its new count completes.
    void add(Pixel p, int level_of_p, const Rgb& radiance, uint32_t sample_index) {
        checked_finite(radiance, p, sample_index);
        Estimate<Real>& e = running_[lattice_.padded_index(p)];
        if (e.count != sample_index) throw std::logic_error("samples of a point must arrive in index order");
        e.add(radiance);
        if (e.count < levels_snapshot_at_.size()) {
            const uint32_t levels = levels_snapshot_at_[e.count] & ~((1u << level_of_p) - 1u);
            for (int l = level_of_p; l < static_cast<int>(n_.size()); ++l) {
                if (levels & (1u << l)) level_estimates_[static_cast<size_t>(l)][lattice_.level_index(p, l)] = e;
            }
        }
        if (e.count == localized_count(level_of_p)) localized_[lattice_.padded_index(p)] = e;
    }

    // Demodulated (ALGORITHM.md §10): p's own Ls summed beside its D (after add), kept at its
    // own count N_level(p) and at the localized count.
    void add_radiance(Pixel p, int level_of_p, const Rgb& radiance) {
        const size_t i = lattice_.padded_index(p);
        RgbT<Real>& sum = radiance_sum_[i];
        for (int c = 0; c < kChannels; ++c) sum[c] += static_cast<Real>(radiance[c]);
        const uint32_t count = running_[i].count;
        if (count == n_[static_cast<size_t>(level_of_p)]) own_radiance_[i] = sum;
        if (count == localized_count(level_of_p)) localized_radiance_[i] = sum;
    }
    // The mean of p's own Ls over its own or its localized count.
    RgbT<Real> own_radiance(Pixel p, int level_of_p) const {
        return mean_of(own_radiance_[lattice_.padded_index(p)], n_[static_cast<size_t>(level_of_p)]);
    }
    RgbT<Real> localized_radiance(Pixel p, int level_of_p) const {
        return mean_of(localized_radiance_[lattice_.padded_index(p)], localized_count(level_of_p));
    }

    const Estimate<Real>& at_level(Pixel p, int level) const {
        return level_estimates_[static_cast<size_t>(level)][lattice_.level_index(p, level)];
    }
    const Estimate<Real>& localized(Pixel p) const { return localized_[lattice_.padded_index(p)]; }

private:
    const Lattice& lattice_;
    std::vector<uint32_t> n_;
    std::vector<uint32_t> drawn_;
    std::vector<uint32_t> localized_count_;
    std::vector<uint32_t> levels_snapshot_at_;  // bit l set at count N_l
    std::vector<Estimate<Real>> running_;
    std::vector<Estimate<Real>> localized_;
    std::vector<std::vector<Estimate<Real>>> level_estimates_;
    std::vector<RgbT<Real>> radiance_sum_, own_radiance_, localized_radiance_;  // demodulated only

    static RgbT<Real> mean_of(const RgbT<Real>& sum, uint32_t count) {
        RgbT<Real> m;
        for (int c = 0; c < kChannels; ++c) m[c] = sum[c] / static_cast<Real>(count);
        return m;
    }
};

// Shades samples [first, end) of `pixels` (or of a whole level) and feeds them to the
// pyramid in index order, splitting the request so that one result stays small. Demodulated,
// the pyramid takes D and keeps Ls beside it.
template <class Real>
void shade_into(Renderer& renderer, const Lattice& lattice, Pyramid<Real>& pyramid, const PixelSet& pixels,
                size_t pixel_count, uint32_t first, uint32_t end, bool demodulate) {
    constexpr size_t kMaxEntries = size_t{1} << 22;
    if (pixel_count == 0 || first >= end) return;
    const uint32_t per_batch = static_cast<uint32_t>(std::max<size_t>(1, kMaxEntries / pixel_count));
    ShadeResult result;
    for (uint32_t a = first; a < end; a = a + std::min(per_batch, end - a)) {
        const uint32_t b = a + std::min(per_batch, end - a);
        renderer.shade(lattice, ShadeRequest{a, b, pixels, SampleStream::shared, demodulate}, result);
        if (demodulate && result.reflected.size() != result.radiance.size()) {
            throw std::logic_error("renderer returned no reflected light D for a demodulated request");
        }
        for (size_t k = 0; k < result.pixels.size(); ++k) {
            const Pixel p = result.pixels[k];
            const int level_of_p = lattice.level_of(p);
            for (uint32_t i = a; i < b; ++i) {
                const size_t e = result.index(k, i);
                if (demodulate) {
                    pyramid.add(p, level_of_p, result.reflected[e], i);
                    pyramid.add_radiance(p, level_of_p, checked_finite(result.radiance[e], p, i));
                } else {
                    pyramid.add(p, level_of_p, result.radiance[e], i);
                }
            }
        }
    }
}

template <class Real>
Rgb to_rgb(const RgbT<Real>& v) {
    return Rgb::from(v);
}

}  // namespace

Image Reconstruction::cropped() const {
    Image out(lattice.width(), lattice.height());
    for (int y = 0; y < out.height; ++y) {
        for (int x = 0; x < out.width; ++x) out.at(x, y) = padded.at(x, y);
    }
    return out;
}

double Reconstruction::spp() const {
    return static_cast<double>(shaded_samples) / (static_cast<double>(lattice.width()) * lattice.height());
}

double Reconstruction::primary_spp() const {
    return static_cast<double>(primary_samples) / (static_cast<double>(lattice.width()) * lattice.height());
}

void require_level_zero_samples(const Lattice& lattice, const HierarchicalParams& params,
                                const std::vector<uint32_t>& n_per_level) {
    if (n_per_level[0] == 0) {
        throw std::invalid_argument("a budget of " + std::to_string(params.spp) + " spp gives N_0 = 0 samples on level 0 (" +
                                    std::to_string(lattice.points(0)) + " points of " +
                                    std::to_string(lattice.padded_pixels()) +
                                    "): raise the spp, lower alpha or use fewer levels");
    }
}

void require_renderer_supports(const Renderer& renderer, const HierarchicalParams& params) {
    if (params.primary_passes()) require_primary_passes(renderer.scene());
    if (params.demodulate) require_split_shading(renderer.scene());
}

std::array<uint64_t, kPointFlagCount> Reconstruction::flag_counts() const {
    std::array<uint64_t, kPointFlagCount> counts{};
    for (PointFlag f : flags) ++counts[static_cast<size_t>(f)];
    return counts;
}

template <class Real>
Reconstruction reconstruct_hierarchical(Renderer& renderer, const Lattice& lattice, const HierarchicalParams& params) {
    validate(params);
    if (params.levels != lattice.levels()) {
        throw std::invalid_argument("parameters ask for m = " + std::to_string(params.levels) +
                                    " levels but the lattice has " + std::to_string(lattice.levels()));
    }
    const uint64_t needed = reconstruction_memory_bytes(lattice, sizeof(Real));
    const uint64_t limit = params.memory_limit_bytes != 0 ? params.memory_limit_bytes : physical_memory_bytes();
    if (limit != 0 && needed > limit) {
        const double gib = 1024.0 * 1024.0 * 1024.0;
        throw std::invalid_argument("image " + std::to_string(lattice.width()) + "x" + std::to_string(lattice.height()) +
                                    " padded to " + std::to_string(lattice.padded_width()) + "x" +
                                    std::to_string(lattice.padded_height()) + " (m = " + std::to_string(lattice.levels()) +
                                    ") needs " + std::to_string(static_cast<double>(needed) / gib) +
                                    " GiB for the reconstruction, more than the " +
                                    std::to_string(static_cast<double>(limit) / gib) + " GiB available");
    }
    const int m = lattice.levels();
    const size_t padded_pixels = static_cast<size_t>(lattice.padded_pixels());
    Reconstruction out{.lattice = lattice,
                       .n_per_level = samples_per_level(lattice, params),
                       .padded = Image(lattice.padded_width(), lattice.padded_height()),
                       .flags = std::vector<PointFlag>(padded_pixels, PointFlag::base),
                       .reasons = std::vector<uint8_t>(padded_pixels, reason_none),
                       .estimate = Image(lattice.padded_width(), lattice.padded_height()),
                       .corrector = Image(lattice.padded_width(), lattice.padded_height())};
    const std::vector<uint32_t>& n = out.n_per_level;
    require_level_zero_samples(lattice, params, n);
    require_renderer_supports(renderer, params);
    const bool demodulate = params.demodulate;
    out.demodulated = demodulate;
    out.surface_predictor = params.surface_predictor;
    out.shared_zeros = params.shared_zeros;

    // §9: the primary passes, the per-pixel aggregates and (criterion 4) the Z pyramid.
    if (params.primary_passes()) {
        out.geometry = render_primary_passes(renderer, lattice, params.primary_spp);
        out.primary_samples = static_cast<uint64_t>(params.primary_spp) * static_cast<uint64_t>(lattice.padded_pixels());
        if (params.geometry_criterion) out.z_pyramid = build_z_pyramid(lattice, out.geometry);
    }
    Pyramid<Real> pyramid(lattice, n, static_cast<uint32_t>(params.n_fail), demodulate);

    // Estimation: sample i is needed by every point of the finest level that still draws it,
    // so consecutive samples with the same finest level form one lattice-level request.
    for (int finest = m; finest >= 0; --finest) {
        const uint32_t first = finest == m ? 0 : pyramid.drawn(finest + 1);
        shade_into(renderer, lattice, pyramid, PixelSet::lattice_level(finest),
                   static_cast<size_t>(lattice.points(finest)), first, pyramid.drawn(finest), demodulate);
    }

    // L̂ (demodulated: D̂) of every point, which the finer levels' predictors read.
    std::vector<RgbT<Real>> reconstructed(static_cast<size_t>(lattice.padded_pixels()));
    auto value = [&](Pixel p) -> RgbT<Real>& { return reconstructed[lattice.padded_index(p)]; };
    auto flag = [&](Pixel p) -> PointFlag& { return out.flags[lattice.padded_index(p)]; };
    auto iz_of = [&](Pixel p) { return out.geometry[lattice.padded_index(p)].iz; };

    // Δ_0: L̂ = E_0  (§5)
    for (const Pixel& p : lattice.new_points(0)) {
        value(p) = estimate_value(pyramid.at_level(p, 0));
        out.estimate.at(p.x, p.y) = to_rgb(value(p));
    }

    const DecisionConstants<Real> constants = decision_constants<Real>(params);

    for (int l = 1; l <= m; ++l) {
        const uint32_t n_l = n[static_cast<size_t>(l)];
        std::vector<Pixel> localized;
        for (const Pixel& p : lattice.new_points(l)) {
            const Neighbours nb = lattice.neighbours(p);
            PointInputs<Real> in;
            in.k = nb.count;
            for (int j = 0; j < nb.count; ++j) in.neighbour_values[j] = value(nb.q[j]);
            in.has_estimates = n_l > 0;
            if (in.has_estimates) {
                in.estimate_p = pyramid.at_level(p, l);
                for (int j = 0; j < nb.count; ++j) in.estimate_q[j] = pyramid.at_level(nb.q[j], l);
            } else {
                for (int j = 0; j < nb.count; ++j) {
                    const PointFlag f = flag(nb.q[j]);
                    in.neighbour_localized |= f == PointFlag::local || f == PointFlag::failsafe;
                }
            }
            equations::GeometryInputs geometry;
            if (params.geometry_criterion) {
                geometry = geometry_inputs(lattice, out.z_pyramid.at(lattice, p, l), p, l, nb, iz_of);
                in.geometry = &geometry;
            }
            equations::SurfaceInputs surface;
            if (params.surface_predictor) {
                surface = surface_inputs(lattice, p, nb, [&](Pixel q) -> const PixelGeometry& {
                    return out.geometry[lattice.padded_index(q)];
                });
                in.surface = &surface;
            }
            const PointDecision<Real> d = decide_point(in, constants);
            out.surface_predicted += d.surface_predicted ? 1 : 0;
            out.zeros_exempted += d.zeros_exempted ? 1 : 0;
            for (size_t part = 0; part < kGeometryParts.size(); ++part) {
                if (d.geometry_parts & kGeometryParts[part].bit) ++out.geometry_parts[part];
            }
            if (in.has_estimates) {
                out.estimate.at(p.x, p.y) = to_rgb(d.estimate);
                out.corrector.at(p.x, p.y) = to_rgb(d.lambda);
            }
            if (d.outcome != PointOutcome::localized) {
                if (d.surface_predicted) out.reasons[lattice.padded_index(p)] = kSurfacePredictedMark;
                value(p) = d.value;
                flag(p) = d.outcome == PointOutcome::hierarchical ? PointFlag::hierarchical : PointFlag::interpolated;
                continue;
            }
            out.reasons[lattice.padded_index(p)] = d.reasons;
            localized.push_back(p);
        }

        // Localized: L̂ = E over the first max(N_l, N_fail) samples, drawing the missing ones
        // in one masked pass over the localized points of this level.
        const uint32_t target = pyramid.localized_count(l);
        const uint32_t drawn = pyramid.drawn(l);
        if (target > drawn && !localized.empty()) {
            const size_t count = localized.size();
            shade_into(renderer, lattice, pyramid, PixelSet::list(localized), count, drawn, target, demodulate);
            out.failsafe_extra_samples += static_cast<uint64_t>(target - drawn) * count;
        }
        for (const Pixel& p : localized) {
            value(p) = estimate_value(pyramid.localized(p));
            flag(p) = n_l >= static_cast<uint32_t>(params.n_fail) ? PointFlag::local : PointFlag::failsafe;
        }
    }

    out.level_estimates.resize(static_cast<size_t>(m) + 1);
    for (int l = 0; l <= m; ++l) {
        if (n[static_cast<size_t>(l)] == 0) continue;
        Reconstruction::LevelEstimates& level = out.level_estimates[static_cast<size_t>(l)];
        for (const Pixel& p : lattice.lattice_points(l)) {
            const Estimate<Real>& e = pyramid.at_level(p, l);
            level.mean.push_back(to_rgb(estimate_value(e)));
            level.min.push_back(to_rgb(e.min));
            level.max.push_back(to_rgb(e.max));
        }
    }

    // Emitter edges (hab's extension, docs/design.md): N_e primary samples of each, for its
    // emission term below.
    const auto own_count = [&](PointFlag point_flag, Pixel p) -> uint32_t {
        if (point_flag == PointFlag::hierarchical || point_flag == PointFlag::interpolated) return 0;  // predicted
        const int level_of_p = lattice.level_of(p);
        return edge_own_count(level_of_p, n[0], pyramid.localized_count(level_of_p));
    };
    const EdgeEmission<Real> edges =
        params.emitter_edge_samples > 0
            ? edge_emission<Real>(renderer, lattice, out.geometry, params.emitter_edge_samples,
                                  [&](Pixel p) { return own_count(out.flags[lattice.padded_index(p)], p); })
            : EdgeEmission<Real>{};
    out.emitter_edge_pixels = edges.pixels.size();
    out.primary_samples += static_cast<uint64_t>(edges.pixels.size()) * params.emitter_edge_samples;

    // The output: L̂, or demodulated (§10) a point's own mean Ls where it was estimated from its
    // own samples and L̄e + ρ̄ · D̂ where D̂ was predicted.
    out.samples.resize(static_cast<size_t>(lattice.padded_pixels()));
    if (demodulate) out.reflected = Image(lattice.padded_width(), lattice.padded_height());
    for (int y = 0; y < lattice.padded_height(); ++y) {
        for (int x = 0; x < lattice.padded_width(); ++x) {
            const Pixel p{x, y};
            const size_t index = lattice.padded_index(p);
            if (demodulate) {
                out.reflected.at(x, y) = to_rgb(value(p));
                const PixelGeometry& g = out.geometry[index];
                const int level_of_p = lattice.level_of(p);
                const typename EdgeEmission<Real>::Entry* edge = edges.find(index);
                const auto estimated_from = [&](const RgbT<Real>& own) {  // its own samples' mean Ls
                    out.padded.at(x, y) =
                        to_rgb(edge != nullptr && edge->corrects ? with_edge_emission(own, edge->own, edge->all) : own);
                };
                switch (out.flags[index]) {
                    case PointFlag::base: estimated_from(pyramid.own_radiance(p, level_of_p)); break;
                    case PointFlag::local:
                    case PointFlag::failsafe: estimated_from(pyramid.localized_radiance(p, level_of_p)); break;
                    case PointFlag::hierarchical:
                    case PointFlag::interpolated:
                        out.padded.at(x, y) =
                            to_rgb(edge != nullptr ? remodulated_with_edge(edge->all, g.albedo, value(p))
                                                   : remodulated(g.emission, g.albedo, value(p)));
                        break;
                }
            } else {
                out.padded.at(x, y) = to_rgb(value(p));
            }
            out.samples[index] = pyramid.samples_of(p);
            out.shaded_samples += pyramid.samples_of(p);
        }
    }
    return out;
}

template Reconstruction reconstruct_hierarchical<double>(Renderer&, const Lattice&, const HierarchicalParams&);
template Reconstruction reconstruct_hierarchical<float>(Renderer&, const Lattice&, const HierarchicalParams&);

}  // namespace hab

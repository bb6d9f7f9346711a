// The controller model against the golden model: with fp32 words and the same samples, the
// final image, the flags, the reasons and the shaded-sample counts are bit-identical to
// reconstruct_hierarchical<float>, under both schedules. At every pass boundary the pyramid's
// records (count, Σ, min, max) of every pixel the pass touched, running and scattered to the
// level stores, are compared with fp32 statistics computed from the renderer directly, keyed
// by pass, level and pixel; at most five differences are printed.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <bit>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "hw_model/controller/controller.hpp"
#include "hw_model/golden_model.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/support.hpp"

using namespace hab;
using namespace hab::ctl;
using hab::test::grey;
using hab::test::integrand_renderer;

namespace {

// A noisy integrand with an edge, a ramp and noise in a third dimension: every flag occurs.
Integrand noisy_integrand() {
    return [](const SampleContext& s) {
        const double u = s.film_x / s.image_width, v = s.film_y / std::max(1, s.image_height);
        const double edge = u + 0.3 * v > 0.6 ? 0.8 : 0.1;
        const double noise = 0.4 * (s.t[2] - 0.5);
        const double value = std::clamp(edge * (0.5 + 0.5 * v) + noise * (u > 0.3 ? 1.0 : 0.0), 0.0, 1.0);
        ShadedSample out = grey(value);
        out.radiance[1] = static_cast<float>(value * value);
        out.depth = static_cast<float>(1.0 + (edge > 0.5 ? 1.0 : 0.0) + 0.1 * s.t[2]);
        return out;
    };
}

// The same with the geometry of ALGORITHM.md §9 (two objects along the edge, a crease and a
// depth step of one of them, a strip that emits) and the split Ls = Le + ρ D of §10 (an albedo
// that changes inside the objects): criterion 4 and demodulation have something to act on.
std::unique_ptr<FunctionRenderer> noisy_geometry_renderer() {
    SceneInfo info{"noisy-geometry", "a noisy integrand with geometry", 3, 1.0f, 0, 0};
    info.primary_passes = true;
    info.splits_shading = true;
    info.reflected_bound = 2.0f;
    const auto albedo = [](double u, double v) { return u < 0.45 ? 0.5f : (v < 0.5 ? 0.8f : 0.6f); };
    const auto emits = [](double u, double v) { return v < 0.12 && u > 0.2 && u < 0.4; };
    Integrand shade = [albedo, emits, base = noisy_integrand()](const SampleContext& s) {
        const double u = s.film_x / s.image_width, v = s.film_y / std::max(1, s.image_height);
        ShadedSample out = base(s);
        const float a = albedo(u, v);
        for (int c = 0; c < kChannels; ++c) out.reflected[c] = out.radiance[c] / a;
        if (emits(u, v)) {
            out.reflected = Rgb{};
            out.radiance = Rgb{{0.9f, 0.9f, 0.9f}};
        }
        return out;
    };
    PrimaryFunction primary = [albedo, emits](const SampleContext& s) {
        const double u = s.film_x / s.image_width, v = s.film_y / std::max(1, s.image_height);
        PrimarySample h;
        const bool far = u + 0.3 * v > 0.6;
        h.object = emits(u, v) ? 2 : far ? 1 : 0;
        h.depth = static_cast<float>(far ? 2.0 + (v > 0.7 ? 0.5 : 0.0) : 1.0 + 0.2 * u);
        h.normal = u > 0.8 ? std::array<float, 3>{0.6f, 0.0f, 0.8f} : std::array<float, 3>{0.0f, 0.0f, 1.0f};
        if (emits(u, v)) {
            h.emission = Rgb{{0.9f, 0.9f, 0.9f}};
        } else {
            h.albedo = Rgb::splat(albedo(u, v));
        }
        return h;
    };
    return std::make_unique<FunctionRenderer>(info, make_sampler(SamplerKind::random, 11, 3), shade, primary);
}

bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }
bool same_bits(const Rgb& a, const Rgb& b) {
    return same_bits(a[0], b[0]) && same_bits(a[1], b[1]) && same_bits(a[2], b[2]);
}

std::string text(const Rgb& v) {
    std::ostringstream out;
    out.precision(9);
    out << "(" << v[0] << ", " << v[1] << ", " << v[2] << ")";
    return out.str();
}

// Collects differences, keeps the first few for the report.
struct Differences {
    uint64_t count = 0;
    std::vector<std::string> first;
    void add(const std::string& what) {
        if (++count <= 5) first.push_back(what);
    }
    std::string report() const {
        std::string out = std::to_string(count) + " difference(s)";
        for (const std::string& s : first) out += "\n  " + s;
        return out;
    }
};

// Reference fp32 prefix statistics of every pixel, straight from the renderer (of D when
// demodulated).
class Reference {
public:
    Reference(Renderer& renderer, const Lattice& lattice, const std::vector<uint32_t>& samples, bool demodulated = false)
        : lattice_(lattice) {
        prefix_.resize(static_cast<size_t>(lattice.padded_pixels()));
        ShadeResult result;
        for (int y = 0; y < lattice.padded_height(); ++y) {
            for (int x = 0; x < lattice.padded_width(); ++x) {
                const Pixel p{x, y};
                const uint32_t n = samples[lattice.padded_index(p)];
                auto& prefix = prefix_[lattice.padded_index(p)];
                prefix.resize(static_cast<size_t>(n) + 1);
                if (n == 0) continue;
                renderer.shade(lattice, ShadeRequest{0, n, PixelSet::list({p}), SampleStream::shared, demodulated}, result);
                SampleStatistics<float> s;
                for (uint32_t i = 0; i < n; ++i) {
                    s.add((demodulated ? result.reflected : result.radiance)[result.index(0, i)]);
                    prefix[i + 1] = s;
                }
            }
        }
    }
    // Statistics over the first `count` samples of p; nullptr when the golden run drew fewer.
    const SampleStatistics<float>* at(Pixel p, uint32_t count) const {
        const auto& prefix = prefix_[lattice_.padded_index(p)];
        return count < prefix.size() ? &prefix[count] : nullptr;
    }

private:
    const Lattice& lattice_;
    std::vector<std::vector<SampleStatistics<float>>> prefix_;
};

void compare_record(Differences& d, const std::string& key, const PointRecord& got, const SampleStatistics<float>* want,
                    uint32_t want_count) {
    if (want == nullptr) {
        d.add(key + ": count " + std::to_string(want_count) + " beyond the samples the golden model drew");
        return;
    }
    if (got.count != want_count) d.add(key + ": count " + std::to_string(got.count) + ", want " + std::to_string(want_count));
    if (!same_bits(got.sum, want->sum)) d.add(key + ": sum " + text(got.sum) + ", want " + text(want->sum));
    if (!same_bits(got.min, want->min)) d.add(key + ": min " + text(got.min) + ", want " + text(want->min));
    if (!same_bits(got.max, want->max)) d.add(key + ": max " + text(got.max) + ", want " + text(want->max));
    if (got.zeros != want->zeros) {
        d.add(key + ": zeros " + std::to_string(got.zeros) + ", want " + std::to_string(want->zeros));
    }
}

struct Case {
    std::string scene;  // "softshadow", "scanline" or "noisy"
    int width, height, levels;
    double spp, alpha;
    int n_fail;
    bool propagate = false;
    bool geometry = false;     // criterion 4 (ALGORITHM.md §9)
    bool demodulate = false;   // §10
    const char* dram = nullptr;  // a DRAM preset for the memory (refreshing often), else the flat memory
    bool tiled_cache = false;    // a small record cache and the tile-ordered renderer port
    bool surface = false;        // the surface predictor (needs geometry)
    bool pow2_levels = false;    // N_l floored to powers of two
    bool shared_zeros = false;   // criterion 3's shared-zeros exemption
    uint32_t edge_samples = 0;   // emitter-edge samples N_e (needs demodulation)
};

std::unique_ptr<Renderer> make_renderer(const std::string& scene) {
    if (scene == "noisy") return integrand_renderer(noisy_integrand(), 3, 11, SamplerKind::random);
    if (scene == "noisy-geometry") return noisy_geometry_renderer();
    const SceneInfo& info = find_analytic_scene(scene).info;
    return make_analytic_scene(scene, make_sampler(SamplerKind::sobol, 3, info.sample_dimensions));
}

const std::vector<Case>& cases();

std::array<uint64_t, kPointFlagCount> check_case(const Case& c, SchedulePolicy policy) {
    INFO((c.dram != nullptr ? c.dram : "flat") << " memory, " << c.scene << " " << c.width << "x" << c.height << " m=" << c.levels << " spp=" << c.spp << " alpha=" << c.alpha
                 << " nfail=" << c.n_fail << " propagate=" << c.propagate << " geometry=" << c.geometry
                 << " demodulate=" << c.demodulate << " tiled_cache=" << c.tiled_cache << " surface=" << c.surface << " pow2_levels=" << c.pow2_levels << " shared_zeros=" << c.shared_zeros << " edge_samples=" << c.edge_samples << " schedule=" << to_string(policy));
    auto renderer = make_renderer(c.scene);
    const Lattice lattice(c.width, c.height, c.levels);
    HierarchicalParams params;
    params.levels = c.levels;
    params.spp = c.spp;
    params.alpha = c.alpha;
    params.n_fail = c.n_fail;
    params.propagate_localization = c.propagate;
    params.geometry_criterion = c.geometry;
    params.demodulate = c.demodulate;
    params.surface_predictor = c.surface;
    params.power_of_two_levels = c.pow2_levels;
    params.shared_zeros = c.shared_zeros;
    params.emitter_edge_samples = c.edge_samples;
    params.primary_spp = 3;
    params.radiance_bound = c.demodulate ? renderer->scene().reflected_bound : renderer->scene().radiance_bound;
    const Reconstruction golden = reconstruct_hierarchical<float>(*renderer, lattice, params);
    const Reference reference(*renderer, lattice, golden.samples, c.demodulate);
    if (c.shared_zeros) CHECK(golden.zeros_exempted > 0);  // the exemption acted (the case tests something)
    if (c.edge_samples > 0) CHECK(golden.emitter_edge_pixels > 0);

    ControllerConfig config;
    config.memory.latency_cycles = 7;
    config.renderer_port.submission_setup_cycles = 3;
    if (c.dram != nullptr) {  // the timing changes, the values must not
        config.memory.kind = "dram";
        config.memory.dram = dram_preset(c.dram);
        config.memory.dram.t_refi = 3 * config.memory.dram.t_rfc;
        config.memory.sram.bytes = 30000;  // and a level store of the coarse levels
        if (std::string(c.dram) == "hbm2") config.memory.record_order = "level";  // their per-pixel records too
    }
    if (c.tiled_cache) {  // the order across points and the memory's timing change, the values must not
        config.memory.cache.bytes = 4096;
        config.memory.cache.ways = 2;
        config.memory.cache.writeback_buffer = 8;
        config.renderer_port.order = "tile";
        config.renderer_port.tile_points = 4;
        config.renderer_port.tile_samples = 3;
    }
    Controller controller(*renderer, lattice, params, config, policy);
    Differences lockstep;
    uint64_t boundaries = 0;
    bool geometry_compared = false;
    controller.on_pass_done = [&](const PassRequest& pass, uint64_t, const PyramidStore& store) {
        ++boundaries;
        if (pass.kind == PassKind::primary) {  // the G-buffer and the Z pyramid, built
            geometry_compared = true;
            for (size_t i = 0; i < golden.geometry.size(); ++i) {
                const PixelGeometry& a = store.all_geometry()[i];
                const PixelGeometry& b = golden.geometry[i];
                if (std::memcmp(&a, &b, sizeof(PixelGeometry)) != 0) lockstep.add("G-buffer pixel " + std::to_string(i));
            }
            for (int l = 1; l <= lattice.levels() && c.geometry; ++l) {
                for (const Pixel& p : lattice.new_points(l)) {
                    if (!(store.z(p, l) == golden.z_pyramid.at(lattice, p, l))) {
                        lockstep.add("Z level " + std::to_string(l) + " (" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")");
                    }
                }
            }
            return;
        }
        for (const Pixel& p : resolve_pixels(lattice, pass.pixels)) {
            const int own = lattice.level_of(p);
            const std::string key = "pass " + std::to_string(pass.id) + " level " + std::to_string(own) + " pixel (" +
                                    std::to_string(p.x) + ", " + std::to_string(p.y) + ")";
            // Passes pipeline: the next pass's samples may already be in when this one's last
            // sample retires, so the record holds at least the pass's samples and equals the
            // reference over exactly as many as it holds.
            const PointRecord& running = store.running(p);
            if (running.count < pass.end_sample) {
                lockstep.add(key + ": count " + std::to_string(running.count) + " below the pass's end " +
                             std::to_string(pass.end_sample));
            }
            compare_record(lockstep, key + " running", running, reference.at(p, running.count), running.count);
            // The scatter of figure 3: every level l >= level(p) whose N_l the count has passed.
            for (int l = own; l <= lattice.levels(); ++l) {
                const uint32_t n_l = golden.n_per_level[static_cast<size_t>(l)];
                if (n_l == 0 || n_l > pass.end_sample) continue;
                compare_record(lockstep, key + " level-" + std::to_string(l) + " store", store.at_level(p, l),
                               reference.at(p, n_l), n_l);
            }
        }
    };
    const ControllerResult result = controller.run();
    CHECK(boundaries >= 1);
    CHECK(geometry_compared == params.primary_passes());
    INFO("lockstep at pass boundaries: " << lockstep.report());
    CHECK(lockstep.count == 0);

    const Reconstruction& r = result.reconstruction;
    Differences final_state;
    for (int y = 0; y < lattice.padded_height(); ++y) {
        for (int x = 0; x < lattice.padded_width(); ++x) {
            const Pixel p{x, y};
            const size_t i = lattice.padded_index(p);
            const std::string key = "final level " + std::to_string(lattice.level_of(p)) + " pixel (" + std::to_string(x) +
                                    ", " + std::to_string(y) + ")";
            if (!same_bits(r.padded.at(x, y), golden.padded.at(x, y))) {
                final_state.add(key + ": L " + text(r.padded.at(x, y)) + ", golden " + text(golden.padded.at(x, y)));
            }
            if (r.flags[i] != golden.flags[i]) {
                final_state.add(key + ": flag " + to_string(r.flags[i]) + ", golden " + to_string(golden.flags[i]));
            }
            if (r.reasons[i] != golden.reasons[i]) {
                final_state.add(key + ": reasons " + std::to_string(r.reasons[i]) + ", golden " + std::to_string(golden.reasons[i]));
            }
            if (r.samples[i] != golden.samples[i]) {
                final_state.add(key + ": samples " + std::to_string(r.samples[i]) + ", golden " + std::to_string(golden.samples[i]));
            }
        }
    }
    INFO("final state: " << final_state.report());
    CHECK(final_state.count == 0);
    CHECK(r.shaded_samples == golden.shaded_samples);
    CHECK(r.primary_samples == golden.primary_samples);
    CHECK(r.geometry_parts == golden.geometry_parts);
    CHECK(r.surface_predicted == golden.surface_predicted);
    if (c.surface) CHECK(golden.surface_predicted > 0);
    CHECK(r.reflected == golden.reflected);  // D̂ (demodulated; both empty otherwise)
    CHECK(r.failsafe_extra_samples == golden.failsafe_extra_samples);
    CHECK(r.flag_counts() == golden.flag_counts());
    CHECK(r.corrector == golden.corrector);
    // The level stores hold E_l, min_l and max_l of every point of Λ_l, as the golden model's.
    REQUIRE(r.level_estimates.size() == golden.level_estimates.size());
    for (size_t l = 0; l < r.level_estimates.size(); ++l) {
        INFO("level " << l);
        CHECK(r.level_estimates[l].mean == golden.level_estimates[l].mean);
        CHECK(r.level_estimates[l].min == golden.level_estimates[l].min);
        CHECK(r.level_estimates[l].max == golden.level_estimates[l].max);
    }
    // The scan-out's final frame is the finest level shown 1:1: the cropped image.
    CHECK(result.display == golden.cropped());
    CHECK(result.stats.at("samples.shaded").get<uint64_t>() == golden.shaded_samples);
    return golden.flag_counts();
}

// The cases together must exercise every flag, or the equality says little.
void check_all(SchedulePolicy policy) {
    std::array<uint64_t, kPointFlagCount> total{};
    for (const Case& c : cases()) {
        const auto counts = check_case(c, policy);
        for (int f = 0; f < kPointFlagCount; ++f) total[static_cast<size_t>(f)] += counts[static_cast<size_t>(f)];
    }
    for (int f = 0; f < kPointFlagCount; ++f) {
        INFO("flag " << to_string(static_cast<PointFlag>(f)));
        CHECK(total[static_cast<size_t>(f)] > 0);
    }
}

const std::vector<Case>& cases() {
    static const std::vector<Case> all = {
        // height 1: the paper's scanline algorithm
        {"scanline", 65, 1, 6, 4.0, 0.3, 4},
        {"scanline", 257, 1, 8, 8.0, 0.3, 8},
        {"noisy", 40, 1, 4, 3.0, 0.5, 6},
        {"noisy", 1, 1, 0, 2.0, 0.3, 2},
        // non-power-of-two sizes, padding on both sides
        {"softshadow", 40, 23, 3, 4.0, 0.3, 4},
        {"softshadow", 33, 33, 4, 2.5, 0.3, 3},
        {"softshadow", 130, 67, 5, 4.0, 0.3, 4},
        {"noisy", 50, 23, 3, 4.0, 0.3, 8},
        {"noisy", 29, 17, 2, 9.0, 1.0, 9},
        // fine levels with N_l = 0 (interpolated only), with and without propagation
        {"noisy", 33, 17, 4, 0.5, 0.3, 4, false},
        {"noisy", 33, 17, 4, 0.5, 0.3, 4, true},
        // alpha above the lattice dimension: N_l grows with l
        {"noisy", 17, 9, 2, 8.0, 3.0, 2},
        // ALGORITHM.md §9-§10: every combination of the two switches, also where N_l = 0
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 4, false, true, false},
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 4, false, false, true},
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 8, false, true, true},
        {"noisy-geometry", 33, 17, 4, 0.7, 0.3, 3, false, true, true},
        {"noisy-geometry", 33, 17, 4, 0.7, 0.3, 3, true, true, false},
        {"noisy-geometry", 40, 1, 4, 3.0, 0.5, 6, false, true, true},
        {"softshadow", 40, 23, 3, 4.0, 0.3, 16, false, true, true},
        {"softshadow", 33, 33, 4, 2.5, 1.0, 4, false, true, false},
        {"softshadow", 40, 23, 3, 4.0, 0.3, 16, false, true, true, "hbm2"},
        {"noisy", 29, 17, 3, 6.0, 0.3, 6, true, false, false, "lpddr4-3200"},
        // a record cache and tile order, on the flat memory and on a DRAM with a level store
        {"noisy", 50, 23, 3, 4.0, 0.3, 8, false, false, false, nullptr, true},
        {"softshadow", 40, 23, 3, 4.0, 0.3, 16, false, true, true, "lpddr4-3200", true},
        {"noisy-geometry", 33, 17, 4, 0.7, 0.3, 3, true, true, false, nullptr, true},
        // the surface predictor, with and without demodulation, where N_l = 0, on a DRAM
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 4, false, true, false, nullptr, false, true},
        {"noisy-geometry", 33, 17, 4, 0.7, 0.3, 3, true, true, true, nullptr, false, true},
        {"softshadow", 40, 23, 3, 4.0, 0.3, 16, false, true, true, "lpddr4-3200", true, true},
        // N_l floored to powers of two, with everything on and with the paper's method
        {"softshadow", 40, 23, 3, 7.0, 0.3, 16, false, true, true, nullptr, false, true, true},
        {"noisy", 29, 17, 3, 6.0, 0.3, 6, true, false, false, "lpddr4-3200", false, false, true},
        // criterion 3's shared-zeros exemption: with everything on, on a DRAM with a cache, plain
        {"softshadow", 40, 23, 3, 7.0, 0.3, 16, false, true, true, nullptr, false, true, true, true},
        {"softshadow", 40, 23, 3, 4.0, 0.3, 16, false, true, true, "lpddr4-3200", true, true, true, true},
        {"softshadow", 33, 33, 4, 6.0, 0.3, 6, false, false, false, nullptr, false, false, false, true},
        // emitter-edge samples: predicted and own-sample edge pixels (N_e above and below their
        // counts), with everything on, on a DRAM with a record cache, and with N_l = 0 levels
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 4, false, true, true, nullptr, false, true, true, false, 32},
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 8, false, true, true, "lpddr4-3200", true, true, true, false, 6},
        {"noisy-geometry", 33, 17, 4, 0.7, 0.3, 3, false, true, true, nullptr, false, true, false, false, 16},
        // and without the Z pyramid (the G-buffer streamed for the edge pixels alone)
        {"noisy-geometry", 41, 23, 3, 4.0, 0.3, 4, false, false, true, nullptr, false, false, false, false, 12},
    };
    return all;
}

}  // namespace

TEST_CASE("fp32 controller equals the golden model bit for bit, sample-major", "[controller][equality]") {
    check_all(SchedulePolicy::sample_major);
}

TEST_CASE("fp32 controller equals the golden model bit for bit, level-major", "[controller][equality]") {
    check_all(SchedulePolicy::level_major);
}

TEST_CASE("the lockstep comparison catches a corrupted pyramid word", "[controller][equality]") {
    // The comparison must be able to fail: perturb one record at a boundary and see it reported.
    auto renderer = make_renderer("noisy");
    const Lattice lattice(17, 9, 2);
    HierarchicalParams params;
    params.levels = 2;
    const Reconstruction golden = reconstruct_hierarchical<float>(*renderer, lattice, params);
    const Reference reference(*renderer, lattice, golden.samples);
    Controller controller(*renderer, lattice, params, ControllerConfig{});
    Differences d;
    controller.on_pass_done = [&](const PassRequest& pass, uint64_t, const PyramidStore& store) {
        const Pixel p = resolve_pixels(lattice, pass.pixels).front();
        PointRecord corrupted = store.running(p);
        corrupted.sum[1] = std::nextafter(corrupted.sum[1], 2.0f);
        compare_record(d, "pass " + std::to_string(pass.id), corrupted, reference.at(p, corrupted.count), corrupted.count);
    };
    controller.run();
    CHECK(d.count >= 1);
    REQUIRE(!d.first.empty());
    CHECK(d.first[0].find("sum") != std::string::npos);
}

TEST_CASE("emitter edges without the Z pyramid: the G-buffer is streamed once for the edge pixels",
          "[controller][edges]") {
    auto renderer = noisy_geometry_renderer();
    const Lattice lattice(41, 23, 3);
    HierarchicalParams params;
    params.levels = 3;
    params.spp = 4.0;
    params.n_fail = 4;
    params.demodulate = true;
    params.primary_spp = 3;
    params.radiance_bound = renderer->scene().reflected_bound;
    const auto run = [&](uint32_t edge_samples) {
        HierarchicalParams p = params;
        p.emitter_edge_samples = edge_samples;
        ControllerConfig config;
        config.scan_out.enabled = false;
        Controller controller(*renderer, lattice, p, config);
        return controller.run();
    };
    const ControllerResult without = run(0);
    const ControllerResult with = run(12);
    const auto stat = [](const ControllerResult& r, const char* key) { return r.stats.at(key).get<uint64_t>(); };
    const uint64_t edges = with.reconstruction.emitter_edge_pixels;
    REQUIRE(edges > 0);
    // Without edges (and without the Z pyramid) the builder only accumulates; with them it
    // streams every G-buffer record once, then reads an edge record per edge-pass fragment.
    CHECK(stat(without, "geometry.build_cycles") == 0);
    CHECK(stat(with, "geometry.build_cycles") > 0);
    CHECK(stat(with, "memory.geometry.reads") ==
          stat(without, "memory.geometry.reads") + static_cast<uint64_t>(lattice.padded_pixels()) + edges * 12);
}


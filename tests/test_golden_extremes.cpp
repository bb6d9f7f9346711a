// The golden model at the extremes of its parameters and inputs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "hw_model/baselines.hpp"
#include "hw_model/golden_model.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/support.hpp"

using namespace hab;
using hab::test::CountingRenderer;
using hab::test::grey;
using hab::test::integrand_renderer;

namespace {

// Localizes somewhere: a noisy ramp beside a hard edge.
ShadedSample noisy_scene(const SampleContext& s) {
    const double u = s.film_x / s.image_width, v = s.film_y / s.image_height;
    const double base = u + 0.2 * v > 0.55 ? 0.75 : 0.15 + 0.3 * v;
    return grey(std::clamp(base + 0.25 * (s.t[2] - 0.5) * (v > 0.4 ? 1.0 : 0.0), 0.0, 1.0));
}

HierarchicalParams params(int m, double spp, int n_fail) {
    HierarchicalParams p;
    p.levels = m;
    p.spp = spp;
    p.n_fail = n_fail;
    return p;
}

}  // namespace

TEST_CASE("m = 0 is the accumulation buffer", "[golden][extremes]") {
    auto renderer = integrand_renderer(noisy_scene, 3, 21, SamplerKind::sobol);
    for (auto [w, h] : {std::pair{37, 23}, std::pair{64, 1}, std::pair{1, 1}}) {
        for (uint32_t spp : {1u, 5u, 16u}) {
            const auto r = reconstruct_hierarchical<double>(*renderer, Lattice(w, h, 0), params(0, spp, 1));
            const auto accum = render_accumulation_buffer(*renderer, w, h, spp);
            INFO(w << "x" << h << " spp " << spp);
            CHECK(r.cropped() == accum.image);
            CHECK(r.shaded_samples == accum.shaded_samples);
        }
    }
}

TEST_CASE("thresholds 0 with N_fail = N_0 equal the accumulation buffer at N_fail", "[golden][extremes]") {
    // Every point whose candidate differs from its estimate, or whose samples differ, is
    // localized with N_fail = N_0 samples; the others have all samples equal, so any prefix of
    // them is the same value.
    auto renderer = integrand_renderer(noisy_scene, 3, 22, SamplerKind::sobol);
    const Lattice lat(33, 29, 3);
    HierarchicalParams p = params(3, 4.0, 0);
    const uint32_t n_0 = samples_per_level(lat, p.spp, p.alpha)[0];
    p.n_fail = static_cast<int>(n_0);
    p.thresholds = RgbT<double>::splat(0.0);
    const auto r = reconstruct_hierarchical<double>(*renderer, lat, p);
    const auto accum = render_accumulation_buffer(*renderer, 33, 29, n_0);
    CHECK(r.cropped() == accum.image);
    const auto flags = r.flag_counts();
    CHECK(flags[static_cast<size_t>(PointFlag::failsafe)] > flags[static_cast<size_t>(PointFlag::hierarchical)]);
}

TEST_CASE("infinite thresholds leave only the range criterion, and an infinite bound only its lower end",
          "[golden][extremes]") {
    // Criteria 2 and 3 compare with the thresholds and never fire; criterion 1 still catches
    // a candidate below 0, which no bound can make valid.
    auto renderer = integrand_renderer(noisy_scene, 3, 23, SamplerKind::sobol);
    const Lattice lat(50, 40, 4);
    HierarchicalParams p = params(4, 6.0, 50);
    p.thresholds = RgbT<double>::splat(INFINITY);
    p.radiance_bound = INFINITY;
    CountingRenderer counting(*renderer);
    const auto r = reconstruct_hierarchical<double>(counting, lat, p);
    uint64_t localized = 0;
    for (size_t i = 0; i < r.flags.size(); ++i) {
        if (r.flags[i] == PointFlag::local || r.flags[i] == PointFlag::failsafe) {
            ++localized;
            CHECK(r.reasons[i] == reason_range);
        }
    }
    CHECK(localized < r.flags.size() / 100);
    uint64_t budget = 0;
    for (int l = 0; l <= 4; ++l) budget += lat.new_points(l).size() * r.n_per_level[static_cast<size_t>(l)];
    CHECK(counting.total == budget + r.failsafe_extra_samples);

    p.thresholds = {{0.4, 0.3, 0.6}};  // the same run with finite thresholds localizes more
    const auto finite = reconstruct_hierarchical<double>(*renderer, lat, p);
    const auto flags = finite.flag_counts();
    CHECK(flags[static_cast<size_t>(PointFlag::local)] + flags[static_cast<size_t>(PointFlag::failsafe)] > localized);
}

TEST_CASE("alpha = 0 and a large alpha: accounting stays exact when N_l grows with l", "[golden][extremes]") {
    auto renderer = integrand_renderer(noisy_scene, 3, 24, SamplerKind::sobol);
    const Lattice lat(33, 33, 3);
    for (double alpha : {0.0, 3.0, 6.0}) {
        HierarchicalParams p = params(3, 8.0, 4);
        p.alpha = alpha;
        const auto n = samples_per_level(lat, p.spp, p.alpha);
        if (alpha > 2.0) REQUIRE(n[3] > n[2]);  // beyond the lattice dimension the rates grow
        if (n[0] == 0) {
            CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*renderer, lat, p), Catch::Contains("N_0 = 0"));
            continue;
        }
        CountingRenderer counting(*renderer);
        const auto r = reconstruct_hierarchical<double>(counting, lat, p);
        INFO("alpha " << alpha);
        CHECK(counting.total == r.shaded_samples);
        const auto drawn = samples_drawn_per_level(n);
        for (const Pixel& q : lat.new_points(0)) CHECK(r.samples[lat.padded_index(q)] == drawn[0]);
    }
}

TEST_CASE("a zero-variance image stays exact when N_l grows with l", "[golden][extremes]") {
    const Lattice lat(17, 17, 2);
    auto renderer = integrand_renderer([](const SampleContext& s) {
        return grey(0.05 + 0.9 * std::fmod(0.37 * s.pixel.x + 0.61 * s.pixel.y, 1.0));
    });
    HierarchicalParams p = params(2, 30.0, 2);
    p.alpha = 4.0;
    const auto n = samples_per_level(lat, p.spp, p.alpha);
    REQUIRE(n[0] >= 1);
    REQUIRE(n[2] > n[1]);
    const auto r = reconstruct_hierarchical<double>(*renderer, lat, p);
    for (int y = 0; y < 17; ++y) {
        for (int x = 0; x < 17; ++x) {
            CHECK(r.padded.at(x, y)[0] == Approx(0.05 + 0.9 * std::fmod(0.37 * x + 0.61 * y, 1.0)).margin(1e-6));
        }
    }
}

TEST_CASE("tiny and huge radiance: contrast is scale-free, so flags agree and values scale exactly",
          "[golden][extremes]") {
    // Powers of two scale every float exactly: 2^-27 is about 7e-9, 2^20 about 1e6.
    const Lattice lat(40, 30, 3);
    auto run = [&](double scale) {
        auto renderer = integrand_renderer([scale](const SampleContext& s) {
            ShadedSample v = noisy_scene(s);
            for (int c = 0; c < kChannels; ++c) v.radiance[c] = static_cast<float>(v.radiance[c] * scale);
            return v;
        }, 3, 25, SamplerKind::sobol);
        HierarchicalParams p = params(3, 4.0, 4);
        p.radiance_bound = scale;  // the declared L_max of an HDR (or a very dim) scene
        return reconstruct_hierarchical<double>(*renderer, lat, p);
    };
    const auto unit = run(1.0);
    for (double scale : {std::ldexp(1.0, -27), std::ldexp(1.0, 20)}) {
        const auto scaled = run(scale);
        INFO("scale " << scale);
        CHECK(scaled.flags == unit.flags);
        CHECK(scaled.samples == unit.samples);
        bool values_scale = true;
        for (size_t i = 0; i < unit.padded.pixels.size(); ++i) {
            for (int c = 0; c < kChannels; ++c) {
                values_scale &= scaled.padded.pixels[i][c] == static_cast<float>(unit.padded.pixels[i][c] * scale);
            }
        }
        CHECK(values_scale);
    }
}

TEST_CASE("small, thin and odd images reconstruct with every point accounted for", "[golden][extremes]") {
    auto renderer = integrand_renderer(noisy_scene, 3, 26, SamplerKind::sobol);
    for (auto [w, h] : {std::pair{1, 1}, std::pair{2, 2}, std::pair{1, 77}, std::pair{77, 1}, std::pair{3, 250},
                        std::pair{101, 37}}) {
        for (int m : {0, 1, 3, 6}) {
            const Lattice lat(w, h, m);
            HierarchicalParams p = params(m, 3.0, 3);
            if (samples_per_level(lat, p.spp, p.alpha)[0] == 0) continue;  // covered by the N_0 = 0 error test
            CountingRenderer counting(*renderer);
            const auto r = reconstruct_hierarchical<double>(counting, lat, p);
            INFO(w << "x" << h << " m=" << m);
            CHECK(r.cropped().width == w);
            CHECK(r.cropped().height == h);
            CHECK(counting.total == r.shaded_samples);
            uint64_t points = 0;
            for (uint64_t c : r.flag_counts()) points += c;
            CHECK(points == static_cast<uint64_t>(lat.padded_pixels()));
            bool finite = true;
            for (const Rgb& v : r.padded.pixels) finite &= all_finite(v);
            CHECK(finite);
        }
    }
}

TEST_CASE("budgets below 1 spp interpolate the fine levels and shade less than 1 spp", "[golden][extremes]") {
    const auto& entry = find_analytic_scene("softshadow");
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 1, entry.info.sample_dimensions));
    for (double spp : {0.05, 0.25, 0.5, 0.9}) {
        const Lattice lat(128, 128, 4);
        HierarchicalParams p = params(4, spp, 1);
        const auto r = reconstruct_hierarchical<double>(*renderer, lat, p);
        INFO("spp " << spp);
        CHECK(r.spp() < 1.0);
        CHECK(r.n_per_level.back() == 0);
        CHECK(r.flag_counts()[static_cast<size_t>(PointFlag::interpolated)] > 0);
    }
}

TEST_CASE("an image beyond the memory limit is refused with its size and the limit", "[golden][extremes]") {
    auto renderer = integrand_renderer(noisy_scene, 3);
    const Lattice lat(3000, 2000, 4);
    HierarchicalParams p = params(4, 4.0, 4);
    p.memory_limit_bytes = uint64_t{256} << 20;
    CHECK(reconstruction_memory_bytes(lat, sizeof(double)) > p.memory_limit_bytes);
    CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*renderer, lat, p),
                      Catch::Contains("3000x2000") && Catch::Contains("GiB"));
    // The whole machine's memory is the default limit: an absurd padding is refused before
    // anything is allocated (2^24 + 1 squared points).
    const Lattice absurd(3, 3, 24);
    CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*renderer, absurd, params(24, 4.0, 4)),
                      Catch::Contains("GiB"));
}

// The golden model against the properties ALGORITHM.md promises.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "hw_model/baselines.hpp"
#include "hw_model/golden_model.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/support.hpp"

using namespace hab;
using hab::test::CountingRenderer;
using hab::test::grey;
using hab::test::integrand_renderer;

namespace {

// The paper's N_l for a scanline of n_m = 2^m + 1 pixels, with n_l = 2^l + 1 (section 3.1).
double paper_samples_at_level(double n, int m, int l, double alpha) {
    const double n_m = std::exp2(m) + 1, n_l = std::exp2(l) + 1;
    if (alpha == 0.0) return n * n_m / n_l / (m + 1);
    return n * n_m * std::exp2(alpha * l) * (std::exp2(alpha) - 1) / (n_l * (std::exp2(alpha * (m + 1)) - 1));
}

HierarchicalParams params_for(int m, double spp, double alpha = 0.3, int n_fail = 4) {
    HierarchicalParams p;
    p.levels = m;
    p.spp = spp;
    p.alpha = alpha;
    p.n_fail = n_fail;
    return p;
}

// A noisy integrand with an edge and a soft ramp, so that every flag occurs.
Integrand noisy_edge_integrand() {
    return [](const SampleContext& s) {
        const double u = s.film_x / s.image_width, v = s.film_y / s.image_height;
        const double edge = u + 0.3 * v > 0.6 ? 0.8 : 0.1;
        const double noise = s.dimensions > 2 ? 0.3 * (s.t[2] - 0.5) : 0.0;
        return grey(std::clamp(edge * (0.5 + 0.5 * v) + noise * (u > 0.3 ? 1.0 : 0.0), 0.0, 1.0));
    };
}

}  // namespace

TEST_CASE("N_l of a scanline equals the paper's formula", "[golden][budget]") {
    for (int m : {0, 1, 3, 6, 10}) {
        const Lattice lat((1 << m) + 1, 1, m);
        for (double alpha : {0.0, 0.3, 0.5, 1.0, 2.0}) {
            for (double n : {0.25, 1.0, 3.0, 4.0, 7.5, 64.0}) {
                const auto n_l = samples_per_level(lat, n, alpha);
                REQUIRE(n_l.size() == static_cast<size_t>(m) + 1);
                for (int l = 0; l <= m; ++l) {
                    INFO("m=" << m << " alpha=" << alpha << " N=" << n << " l=" << l);
                    CHECK(n_l[static_cast<size_t>(l)] == static_cast<uint32_t>(std::floor(paper_samples_at_level(n, m, l, alpha))));
                }
            }
        }
    }
}

TEST_CASE("N_l floored to powers of two: the formula's N_l, each floored to a power of two", "[golden][budget]") {
    CHECK(power_of_two_floor(0) == 0);
    CHECK(power_of_two_floor(1) == 1);
    CHECK(power_of_two_floor(2) == 2);
    CHECK(power_of_two_floor(3) == 2);
    CHECK(power_of_two_floor(231) == 128);
    CHECK(power_of_two_floor(256) == 256);
    CHECK(power_of_two_floor(0xffffffffu) == 0x80000000u);
    auto renderer = integrand_renderer(noisy_edge_integrand(), 3);
    for (double spp : {2.0, 7.0, 13.0}) {
        const Lattice lat(33, 33, 4);
        HierarchicalParams p = params_for(4, spp, 0.3, 8);
        const std::vector<uint32_t> formula = samples_per_level(lat, p);
        p.power_of_two_levels = true;
        const std::vector<uint32_t> pow2 = samples_per_level(lat, p);
        REQUIRE(pow2.size() == formula.size());
        for (size_t l = 0; l < pow2.size(); ++l) {
            INFO("spp=" << spp << " l=" << l);
            CHECK(pow2[l] <= formula[l]);
            CHECK((formula[l] == 0 ? pow2[l] == 0 : 2 * pow2[l] > formula[l]));
            CHECK((pow2[l] & (pow2[l] - 1)) == 0);
        }
        // The reconstruction runs on them and counts its samples from them.
        const auto r = reconstruct_hierarchical<double>(*renderer, lat, p);
        CHECK(r.n_per_level == pow2);
        uint64_t estimation = 0;
        const std::vector<uint32_t> drawn = samples_drawn_per_level(pow2);
        for (int l = 0; l <= 4; ++l) estimation += static_cast<uint64_t>(drawn[static_cast<size_t>(l)]) * lat.new_points(l).size();
        CHECK(r.shaded_samples - r.failsafe_extra_samples == estimation);
    }
}

TEST_CASE("shaded samples stay within the budget N * P_m apart from failsafe samples", "[golden][budget]") {
    auto renderer = integrand_renderer(noisy_edge_integrand(), 3);
    for (auto [w, h, m] : {std::tuple{65, 1, 6}, std::tuple{40, 1, 4}, std::tuple{33, 33, 4}, std::tuple{50, 23, 3}}) {
        for (double spp : {0.5, 2.0, 4.0, 9.0}) {
            for (double alpha : {0.0, 0.3, 1.0}) {
                const Lattice lat(w, h, m);
                if (samples_per_level(lat, spp, alpha)[0] == 0) continue;
                const auto r = reconstruct_hierarchical<double>(*renderer, lat, params_for(m, spp, alpha, 8));
                INFO(w << "x" << h << " m=" << m << " spp=" << spp << " alpha=" << alpha);
                CHECK(static_cast<double>(r.shaded_samples - r.failsafe_extra_samples) <=
                      spp * static_cast<double>(lat.padded_pixels()));
            }
        }
    }
}

TEST_CASE("a zero-variance integrand is reconstructed exactly for any image", "[golden][exact]") {
    std::mt19937 rng(12345);
    for (auto [w, h, m] : {std::tuple{129, 1, 7}, std::tuple{30, 1, 3}, std::tuple{17, 17, 4}, std::tuple{45, 19, 3},
                           std::tuple{1, 1, 2}, std::tuple{1, 12, 2}}) {
        const Lattice lat(w, h, m);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        std::vector<Rgb> truth(static_cast<size_t>(lat.padded_pixels()));
        for (Rgb& v : truth) v = Rgb{{u(rng), u(rng), u(rng)}};
        auto renderer = integrand_renderer([&](const SampleContext& s) {
            return ShadedSample{truth[lat.padded_index(s.pixel)], 1.0f};
        });
        const auto n_l = samples_per_level(lat, 16.0, 0.3);
        REQUIRE(*std::min_element(n_l.begin(), n_l.end()) >= 1);  // every level corrects
        const auto r = reconstruct_hierarchical<double>(*renderer, lat, params_for(m, 16.0, 0.3, 2));
        const auto rf = reconstruct_hierarchical<float>(*renderer, lat, params_for(m, 16.0, 0.3, 2));
        for (int y = 0; y < lat.padded_height(); ++y) {
            for (int x = 0; x < lat.padded_width(); ++x) {
                for (int c = 0; c < kChannels; ++c) {
                    INFO(w << "x" << h << " pixel " << x << "," << y);
                    const float want = truth[lat.padded_index({x, y})][c];
                    CHECK(r.padded.at(x, y)[c] == Approx(want).margin(1e-6));
                    CHECK(rf.padded.at(x, y)[c] == Approx(want).margin(1e-5));
                }
            }
        }
    }
}

TEST_CASE("with N_l = 0 on the fine levels a bilinear image is interpolated exactly", "[golden][exact]") {
    // 33x33, m = 3, alpha = 0, N = 0.2: N_0 = 2 and N_1 = N_2 = N_3 = 0.
    const Lattice lat(33, 33, 3);
    const auto n_l = samples_per_level(lat, 0.2, 0.0);
    REQUIRE(n_l[0] == 2);
    REQUIRE(n_l[1] == 0);
    REQUIRE(n_l[3] == 0);
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int s0 = lat.stride(0);
    std::vector<double> corner(static_cast<size_t>(lat.points(0)));
    for (double& v : corner) v = u(rng);
    const int cells = lat.level_width(0);
    // The piecewise-bilinear interpolant of random values on Λ_0, evaluated at any pixel.
    auto bilinear = [&](int x, int y) {
        const int i = std::min(x / s0, cells - 2), j = std::min(y / s0, cells - 2);
        const double fx = (x - i * s0) / double(s0), fy = (y - j * s0) / double(s0);
        auto c = [&](int a, int b) { return corner[static_cast<size_t>(b * cells + a)]; };
        return (1 - fx) * (1 - fy) * c(i, j) + fx * (1 - fy) * c(i + 1, j) + (1 - fx) * fy * c(i, j + 1) +
               fx * fy * c(i + 1, j + 1);
    };
    auto renderer = integrand_renderer([&](const SampleContext& s) { return grey(bilinear(s.pixel.x, s.pixel.y)); });
    CountingRenderer counting(*renderer);
    const auto r = reconstruct_hierarchical<double>(counting, lat, params_for(3, 0.2, 0.0, 4));
    for (int y = 0; y < lat.padded_height(); ++y) {
        for (int x = 0; x < lat.padded_width(); ++x) {
            INFO("pixel " << x << "," << y);
            CHECK(r.padded.at(x, y)[0] == Approx(bilinear(x, y)).margin(1e-6));
            if (lat.level_of({x, y}) > 0) CHECK(r.flags[lat.padded_index({x, y})] == PointFlag::interpolated);
        }
    }
    CHECK(r.shaded_samples == 2u * static_cast<uint64_t>(lat.points(0)));
    CHECK(counting.total == r.shaded_samples);
}

namespace {

// W = 3, H = 1, m = 1: level-0 points 0 and 2, level-1 point 1. alpha = 0, N = 8 gives
// N_0 = 6 and N_1 = 4. `q_value(i)` is sample i of both neighbours, `p_value(i)` of point 1.
struct ThreePointCase {
    std::function<double(uint32_t)> q_value;
    std::function<double(uint32_t)> p_value;
    double radiance_bound = 1.0;
    int n_fail = 4;
    bool propagate = false;
    double spp = 8.0;

    struct Outcome {
        Reconstruction r;
        uint64_t samples_shaded_at_p;
    };

    Outcome run_counted() const {
        const Lattice lat(3, 1, 1);
        auto renderer = integrand_renderer([this](const SampleContext& s) {
            return grey(s.pixel.x == 1 ? p_value(s.sample_index) : q_value(s.sample_index));
        });
        CountingRenderer counting(*renderer);
        HierarchicalParams p = params_for(1, spp, 0.0, n_fail);
        p.radiance_bound = radiance_bound;
        p.propagate_localization = propagate;
        auto r = reconstruct_hierarchical<double>(counting, lat, p);
        return {std::move(r), counting.per_pixel.at({1, 0})};
    }
    Reconstruction run() const { return run_counted().r; }
};

constexpr size_t kP = 1;  // padded index of the level-1 point

}  // namespace

TEST_CASE("three-point case has N_0 = 6 and N_1 = 4", "[golden][criteria]") {
    const auto n = samples_per_level(Lattice(3, 1, 1), 8.0, 0.0);
    REQUIRE(n == std::vector<uint32_t>{6, 4});
}

TEST_CASE("criterion 1 fires when the candidate leaves [0, L_max], and only then", "[golden][criteria]") {
    // E_0(q) = 0.85 but the first N_1 = 4 samples of q are 0.5; p is 0.7: c = 0.85 + 0.7 - 0.5 = 1.05.
    ThreePointCase built;
    built.q_value = [](uint32_t i) { return i < 4 ? 0.5 : (6 * 0.85 - 4 * 0.5) / 2; };
    built.p_value = [](uint32_t) { return 0.7; };
    const auto fired = built.run();
    CHECK(fired.reasons[kP] == reason_range);
    CHECK(fired.flags[kP] == PointFlag::local);
    CHECK(fired.padded.pixels[kP][0] == Approx(0.7));

    built.radiance_bound = 2.0;  // the same samples, a bound they stay within
    const auto kept = built.run();
    CHECK(kept.reasons[kP] == reason_none);
    CHECK(kept.flags[kP] == PointFlag::hierarchical);
    CHECK(kept.padded.pixels[kP][0] == Approx(1.05));
}

TEST_CASE("criterion 2 fires when the candidate contrasts with the estimate, and only then", "[golden][criteria]") {
    // q's prefix is 0.1 but E_0(q) = 0.5; p is 0.1: c = 0.5, C(0.5, 0.1) = 0.67 > T1.
    ThreePointCase built;
    built.q_value = [](uint32_t i) { return i < 4 ? 0.1 : (6 * 0.5 - 4 * 0.1) / 2; };
    built.p_value = [](uint32_t) { return 0.1; };
    const auto fired = built.run();
    CHECK(fired.reasons[kP] == reason_candidate_contrast);
    CHECK(fired.flags[kP] == PointFlag::local);

    ThreePointCase against;  // q's prefix equals its full mean: c = E_p exactly
    against.q_value = [](uint32_t) { return 0.5; };
    against.p_value = [](uint32_t) { return 0.1; };
    const auto kept = against.run();
    CHECK(kept.reasons[kP] == reason_none);
    CHECK(kept.flags[kP] == PointFlag::hierarchical);
    CHECK(kept.padded.pixels[kP][0] == Approx(0.1));
}

TEST_CASE("criterion 3 fires on inherent contrast at p or a neighbour, and only then", "[golden][criteria]") {
    ThreePointCase at_p;  // p alternates 0.1, 0.9: C = 0.8 > T2 (green 0.6); mean 0.5 = c
    at_p.q_value = [](uint32_t) { return 0.5; };
    at_p.p_value = [](uint32_t i) { return i % 2 ? 0.9 : 0.1; };
    CHECK(at_p.run().reasons[kP] == reason_inherent_contrast);

    ThreePointCase at_q;  // the neighbours alternate within their first N_1 samples
    at_q.q_value = [](uint32_t i) { return i % 2 ? 0.9 : 0.1; };
    at_q.p_value = [](uint32_t) { return 0.5; };
    const auto fired = at_q.run();
    CHECK((fired.reasons[kP] & reason_inherent_contrast) != 0);

    ThreePointCase against;  // 0.4, 0.6: C = 0.2, below every T2
    against.q_value = [](uint32_t) { return 0.5; };
    against.p_value = [](uint32_t i) { return i % 2 ? 0.6 : 0.4; };
    const auto kept = against.run();
    CHECK(kept.reasons[kP] == reason_none);
    CHECK(kept.flags[kP] == PointFlag::hierarchical);
}

TEST_CASE("a localized point draws exactly max(N_l, N_fail) samples", "[golden][criteria][failsafe]") {
    ThreePointCase c;
    c.q_value = [](uint32_t) { return 0.5; };
    c.p_value = [](uint32_t i) { return i % 2 ? 0.9 : 0.1; };
    for (int n_fail : {0, 2, 4, 5, 20}) {
        c.n_fail = n_fail;
        const auto [r, counted] = c.run_counted();
        INFO("N_fail = " << n_fail);
        const uint32_t expected = std::max<uint32_t>(4, static_cast<uint32_t>(n_fail));
        CHECK(r.samples[kP] == expected);
        CHECK(counted == expected);
        CHECK(r.flags[kP] == (n_fail > 4 ? PointFlag::failsafe : PointFlag::local));
        CHECK(r.failsafe_extra_samples == expected - 4);
        CHECK(r.padded.pixels[kP][0] == Approx(expected % 2 ? (0.1 * (expected / 2 + 1) + 0.9 * (expected / 2)) / expected : 0.5));
    }
}

TEST_CASE("levels without samples localize after a localized neighbour only when propagation is on",
          "[golden][criteria][failsafe]") {
    // 5x5, m = 2, alpha = 0, N = 2.5: N_0 = 5, N_1 = 2, N_2 = 0. The cell centre (2, 2) of
    // level 1 is localized by inherent contrast; its level-2 neighbours take no samples.
    const Lattice lat(5, 5, 2);
    REQUIRE(samples_per_level(lat, 2.5, 0.0) == std::vector<uint32_t>{5, 2, 0});
    auto renderer = integrand_renderer([](const SampleContext& s) {
        return grey(s.pixel == Pixel{2, 2} ? (s.sample_index % 2 ? 0.9 : 0.1) : 0.5);
    });
    auto at = [&](int x, int y) { return lat.padded_index({x, y}); };
    HierarchicalParams p = params_for(2, 2.5, 0.0, 6);
    const auto off = reconstruct_hierarchical<double>(*renderer, lat, p);
    CHECK(off.flags[at(2, 2)] == PointFlag::failsafe);
    CHECK(off.samples[at(2, 2)] == 6);
    CHECK(off.flags[at(1, 2)] == PointFlag::interpolated);
    CHECK(off.samples[at(1, 2)] == 0);
    p.propagate_localization = true;
    const auto on = reconstruct_hierarchical<double>(*renderer, lat, p);
    for (auto [x, y] : {std::pair{1, 2}, std::pair{3, 2}, std::pair{2, 1}, std::pair{2, 3}, std::pair{1, 1},
                        std::pair{3, 3}}) {
        INFO("pixel " << x << "," << y);
        CHECK(on.flags[at(x, y)] == PointFlag::failsafe);
        CHECK(on.reasons[at(x, y)] == reason_neighbour_localized);
        CHECK(on.samples[at(x, y)] == 6);
        CHECK(on.padded.at(x, y)[0] == Approx(0.5));
    }
    CHECK(on.flags[at(0, 1)] == PointFlag::interpolated);  // its neighbours (0,0), (0,2) are not localized
}

TEST_CASE("the shaded-sample count equals a brute-force count of renderer calls", "[golden][accounting]") {
    auto renderer = integrand_renderer(noisy_edge_integrand(), 3, 5, SamplerKind::sobol);
    for (auto [w, h, m, spp] : {std::tuple{65, 1, 6, 4.0}, std::tuple{40, 30, 3, 4.0}, std::tuple{33, 33, 4, 1.0},
                                std::tuple{64, 48, 4, 16.0}}) {
        CountingRenderer counting(*renderer);
        const Lattice lat(w, h, m);
        const auto r = reconstruct_hierarchical<double>(counting, lat, params_for(m, spp, 0.3, 16));
        INFO(w << "x" << h);
        CHECK(counting.total == r.shaded_samples);
        const auto flags = r.flag_counts();
        CHECK(flags[static_cast<size_t>(PointFlag::hierarchical)] > 0);
        CHECK(flags[static_cast<size_t>(PointFlag::failsafe)] + flags[static_cast<size_t>(PointFlag::local)] > 0);
        uint64_t mismatches = 0;
        for (int y = 0; y < lat.padded_height(); ++y) {
            for (int x = 0; x < lat.padded_width(); ++x) {
                const auto it = counting.per_pixel.find({x, y});
                const uint64_t counted = it == counting.per_pixel.end() ? 0 : it->second;
                mismatches += counted != r.samples[lat.padded_index({x, y})];
            }
        }
        CHECK(mismatches == 0);
    }
}

TEST_CASE("the same seed gives bit-identical output and another seed changes it", "[golden][determinism]") {
    const Lattice lat(48, 40, 4);
    auto run = [&](uint64_t seed) {
        auto renderer = integrand_renderer(noisy_edge_integrand(), 3, seed, SamplerKind::sobol);
        return reconstruct_hierarchical<double>(*renderer, lat, params_for(4, 4.0));
    };
    const auto a = run(11), b = run(11), c = run(12);
    CHECK(a.padded == b.padded);
    CHECK(a.flags == b.flags);
    CHECK(a.samples == b.samples);
    CHECK_FALSE(a.padded == c.padded);
}

TEST_CASE("bad parameters are rejected with the parameter named", "[golden][errors]") {
    auto renderer = integrand_renderer(noisy_edge_integrand(), 3);
    const Lattice lat(17, 17, 2);
    auto expect_error = [&](HierarchicalParams p, const std::string& word) {
        p.levels = 2;
        INFO(word);
        CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*renderer, lat, p), Catch::Contains(word));
    };
    HierarchicalParams p;
    p.spp = -1;
    expect_error(p, "spp");
    p = {};
    p.spp = std::nan("");
    expect_error(p, "spp");
    p = {};
    p.alpha = -0.5;
    expect_error(p, "alpha");
    p = {};
    p.n_fail = -1;
    expect_error(p, "n_fail");
    p = {};
    p.thresholds[1] = -0.1;
    expect_error(p, "threshold");
    p = {};
    p.spp = 1e-6;
    expect_error(p, "N_0 = 0");
    p = {};
    p.levels = 3;
    CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*renderer, lat, p), Catch::Contains("levels"));
}

TEST_CASE("non-finite radiance is an error naming the pixel and sample", "[golden][errors]") {
    auto renderer = integrand_renderer([](const SampleContext& s) {
        return grey(s.pixel.x == 4 && s.sample_index == 1 ? std::nan("") : 0.5);
    });
    const Lattice lat(9, 1, 2);
    CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*renderer, lat, params_for(2, 8.0)),
                      Catch::Contains("(4, 0)") && Catch::Contains("sample 1"));
}

TEST_CASE("on the smooth part of the 2D scene hierarchical sampling beats the accumulation buffer at 4 spp",
          "[golden][quality]") {
    const auto& entry = find_analytic_scene("softshadow");
    const int w = entry.info.default_width, h = entry.info.default_height;
    const auto region = entry.smooth_region(w, h);
    REQUIRE(region.has_value());
    auto master_renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 1000003, entry.info.sample_dimensions));
    const Image master = render_independent(*master_renderer, w, h, 1024).image;
    double hierarchical_sum = 0, accum_sum = 0;
    for (uint64_t seed : {1, 2, 3}) {
        auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, seed, entry.info.sample_dimensions));
        HierarchicalParams p;
        p.spp = 4;
        p.levels = 4;
        p.n_fail = 4;
        const auto hier = reconstruct_hierarchical<double>(*renderer, Lattice(w, h, 4), p);
        const auto accum = render_accumulation_buffer(*renderer, w, h, 4);
        const double e_h = rmse_in_rect(hier.cropped(), master, region->x0, region->y0, region->x1, region->y1);
        const double e_a = rmse_in_rect(accum.image, master, region->x0, region->y0, region->x1, region->y1);
        INFO("seed " << seed << ": hierarchical " << e_h << " at " << hier.spp() << " spp, accum " << e_a);
        CHECK(e_h < e_a);
        hierarchical_sum += e_h;
        accum_sum += e_a;
    }
    CHECK(hierarchical_sum < accum_sum);
}

// The images the progressive display shows, checked against the golden model.
#include <catch2/catch.hpp>

#include <random>

#include "cli/display_views.hpp"
#include "cli/png_io.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/support.hpp"

using namespace hab;

namespace {

Reconstruction bilinear_everywhere(const Lattice& lat, std::vector<double>& corners) {
    // The piecewise-bilinear interpolant of random level-0 values; N_l = 0 on every finer level,
    // so the golden model interpolates it level by level.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    corners.resize(static_cast<size_t>(lat.points(0)));
    for (double& v : corners) v = u(rng);
    const int s0 = lat.stride(0), cells = lat.level_width(0);
    auto f = [&, s0, cells](int x, int y) {
        const int i = std::min(x / s0, cells - 2), j = std::min(y / s0, lat.level_height(0) - 2);
        const double fx = (x - i * s0) / double(s0), fy = (y - j * s0) / double(s0);
        auto c = [&](int a, int b) { return corners[static_cast<size_t>(b * cells + a)]; };
        return (1 - fx) * (1 - fy) * c(i, j) + fx * (1 - fy) * c(i + 1, j) + (1 - fx) * fy * c(i, j + 1) + fx * fy * c(i + 1, j + 1);
    };
    auto renderer = test::integrand_renderer([f](const SampleContext& s) { return test::grey(f(s.pixel.x, s.pixel.y)); });
    HierarchicalParams p;
    p.levels = lat.levels();
    p.spp = 0.2;
    p.alpha = 0.0;
    return reconstruct_hierarchical<double>(*renderer, lat, p);
}

// A 21x9 image whose left part flickers between two values from sample to sample: failsafe
// points there, hierarchical ones elsewhere.
Reconstruction noisy_left_part() {
    auto renderer = test::integrand_renderer([](const SampleContext& s) {
        return test::grey(s.film_x < 10 ? (s.sample_index % 2 ? 0.9 : 0.05) : 0.5);
    });
    HierarchicalParams p;
    p.levels = 2;
    p.spp = 4;
    p.n_fail = 12;
    return reconstruct_hierarchical<double>(*renderer, Lattice(21, 9, 2), p);
}

}  // namespace

TEST_CASE("interpolating level 0 to full resolution equals the golden model's level-by-level interpolation",
          "[display]") {
    const Lattice lat(33, 33, 3);
    std::vector<double> corners;
    const Reconstruction r = bilinear_everywhere(lat, corners);
    REQUIRE(r.n_per_level[1] == 0);
    const PyramidSnapshot s = snapshot_of(r);
    const Image up = interpolate_level(s.levels[0], 33, 33);
    for (int y = 0; y < 33; ++y) {
        for (int x = 0; x < 33; ++x) CHECK(up.at(x, y)[0] == Approx(r.padded.at(x, y)[0]).margin(1e-6));
    }
    // At its own lattice points a level is shown as it is.
    const Image level2 = interpolate_level(s.levels[2], 33, 33);
    for (int y = 0; y < 33; y += 2) {
        for (int x = 0; x < 33; x += 2) CHECK(level2.at(x, y) == r.padded.at(x, y));
    }
}

TEST_CASE("the scan-out shows the finest complete level", "[display]") {
    auto renderer = test::integrand_renderer([](const SampleContext& s) { return test::grey(0.25 + 0.5 * s.t[0]); });
    HierarchicalParams p;
    p.levels = 3;
    p.spp = 4;
    const Reconstruction r = reconstruct_hierarchical<double>(*renderer, Lattice(20, 12, 3), p);
    PyramidSnapshot s = snapshot_of(r);
    CHECK(finest_complete_level(s) == 3);
    CHECK(view_image(s, 20, 12, ViewMode::scanout, 0, std::nullopt) == r.cropped());
    // Undo level 3's decisions (mid-frame): the scan-out falls back to level 2, interpolated.
    LevelSnapshot& l3 = s.levels[3];
    for (size_t i = 0; i < l3.flags.size(); ++i) {
        if ((i % static_cast<size_t>(l3.width)) % 2 == 1 || (i / static_cast<size_t>(l3.width)) % 2 == 1) l3.flags[i] = PointFlag::base;
    }
    CHECK(finest_complete_level(s) == 2);
    CHECK(view_image(s, 20, 12, ViewMode::scanout, 0, std::nullopt) == interpolate_level(s.levels[2], 20, 12));
}

TEST_CASE("flag, sample and error views", "[display]") {
    const Reconstruction r = noisy_left_part();
    const PyramidSnapshot s = snapshot_of(r);
    const Image flags = view_image(s, 21, 9, ViewMode::flags, 0, std::nullopt);
    for (int y = 0; y < 9; ++y) {
        for (int x = 0; x < 21; ++x) CHECK(flags.at(x, y) == localization_colour(r.flags[r.lattice.padded_index({x, y})]));
    }
    const Image heat = view_image(s, 21, 9, ViewMode::samples, 0, std::nullopt);
    uint32_t most = 0;
    for (int y = 0; y < 9; ++y) {
        for (int x = 0; x < 21; ++x) most = std::max(most, r.samples[r.lattice.padded_index({x, y})]);
    }
    bool brightest_is_white = false;
    for (int y = 0; y < 9; ++y) {
        for (int x = 0; x < 21; ++x) {
            const uint32_t n = r.samples[r.lattice.padded_index({x, y})];
            if (n == most) brightest_is_white |= heat.at(x, y) == Rgb{{1, 1, 1}};
            if (n == 0) CHECK(heat.at(x, y) == Rgb{{0, 0, 0}});
        }
    }
    CHECK(brightest_is_white);
    const Image same = view_image(s, 21, 9, ViewMode::error, 0, r.cropped());
    for (const Rgb& v : same.pixels) CHECK(v == Rgb{{0, 0, 0}});
    Image off = r.cropped();
    off.at(3, 4) = Rgb{{off.at(3, 4)[0] + 0.2f, off.at(3, 4)[1] + 0.2f, off.at(3, 4)[2] + 0.2f}};
    CHECK(view_image(s, 21, 9, ViewMode::error, 0, off).at(3, 4) == Rgb{{1, 1, 1}});
    CHECK_THROWS_WITH(view_image(s, 21, 9, ViewMode::error, 0, std::nullopt), Catch::Contains("master"));
    CHECK_THROWS_WITH(view_image(s, 21, 9, ViewMode::level, 7, std::nullopt), Catch::Contains("level 7"));
    CHECK_THROWS_WITH(parse_view_mode("heat"), Catch::Contains("scanout"));
}

TEST_CASE("the geometry view shows each pixel's own Z aggregate, geometry-localized points are magenta in the map",
          "[display][geometry]") {
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 2, 4));
    const Lattice lattice(48, 40, 3);
    HierarchicalParams p;
    p.levels = 3;
    p.spp = 4;
    p.geometry_criterion = true;
    const Reconstruction r = reconstruct_hierarchical<double>(*renderer, lattice, p);
    const PyramidSnapshot s = snapshot_of(r);
    const Image view = view_image(s, 48, 40, ViewMode::geometry, 0, std::nullopt);
    size_t white = 0, coloured = 0;
    for (int y = 0; y < 40; ++y) {
        for (int x = 0; x < 48; ++x) {
            const Rgb v = view.at(x, y);
            const int l = lattice.level_of({x, y});
            if (l == 0) {
                CHECK(v == Rgb{});
                continue;
            }
            const int id = r.z_pyramid.at(lattice, {x, y}, l).id;
            if (id == kMixedObject) {
                CHECK(v == Rgb{{1.0f, 1.0f, 1.0f}});  // every normal is +z: no darkening
                ++white;
            } else {
                CHECK(v[0] > 0.0f);
                ++coloured;
            }
        }
    }
    CHECK(white > 0);
    CHECK(coloured > white);
    // The flags view colours geometry-localized points apart.
    const Image flags = view_image(s, 48, 40, ViewMode::flags, 0, std::nullopt);
    size_t magenta = 0;
    for (int y = 0; y < 40; ++y) {
        for (int x = 0; x < 48; ++x) {
            const size_t i = lattice.padded_index({x, y});
            const bool geometric = (r.reasons[i] & reason_geometry) != 0;
            CHECK((flags.at(x, y) == localization_colour(PointFlag::local, reason_geometry)) == geometric);
            magenta += geometric ? 1 : 0;
        }
    }
    CHECK(magenta > 0);
    // With the surface predictor its points are teal, apart from the plain flags.
    p.surface_predictor = true;
    const Reconstruction predicted = reconstruct_hierarchical<double>(*renderer, lattice, p);
    const Image predicted_flags = view_image(snapshot_of(predicted), 48, 40, ViewMode::flags, 0, std::nullopt);
    const Rgb teal = localization_colour(PointFlag::hierarchical, kSurfacePredictedMark);
    CHECK(teal != localization_colour(PointFlag::hierarchical));
    CHECK(teal != localization_colour(PointFlag::local, reason_geometry));
    size_t teal_pixels = 0;
    for (int y = 0; y < 40; ++y) {
        for (int x = 0; x < 48; ++x) {
            const bool marked = (predicted.reasons[lattice.padded_index({x, y})] & kSurfacePredictedMark) != 0;
            CHECK((predicted_flags.at(x, y) == teal) == marked);
            teal_pixels += marked ? 1 : 0;
        }
    }
    CHECK(teal_pixels > 0);
    p.surface_predictor = false;
    // Without the Z pyramid the view is refused.
    p.geometry_criterion = false;
    const PyramidSnapshot plain = snapshot_of(reconstruct_hierarchical<double>(*renderer, lattice, p));
    CHECK_THROWS_WITH(view_image(plain, 48, 40, ViewMode::geometry, 0, std::nullopt), Catch::Contains("no Z pyramid"));
}

TEST_CASE("each view's legend names the colours its image uses", "[display][overlay]") {
    const Reconstruction r = noisy_left_part();
    const PyramidSnapshot s = snapshot_of(r);
    // Flags: every colour in the map has an entry, and the shares count every pixel once.
    const ViewLegend flags = view_legend(s, 21, 9, ViewMode::flags);
    const Image map = view_image(s, 21, 9, ViewMode::flags, 0, std::nullopt);
    for (const Rgb& v : map.pixels) {
        CHECK(std::any_of(flags.entries.begin(), flags.entries.end(), [&](const LegendEntry& e) { return e.colour == v; }));
    }
    double shares = 0;
    for (const LegendEntry& e : flags.entries) shares += std::stod(e.label.substr(e.label.rfind(' ') + 1));
    CHECK(shares == Approx(100.0).margin(0.3));
    const size_t failsafe = static_cast<size_t>(std::count_if(map.pixels.begin(), map.pixels.end(), [](const Rgb& v) {
        return v == localization_colour(PointFlag::failsafe);
    }));
    REQUIRE(failsafe > 0);
    char expected_share[32];
    std::snprintf(expected_share, sizeof expected_share, "FAILSAFE %.1f%%", 100.0 * static_cast<double>(failsafe) / (21 * 9));
    CHECK(std::any_of(flags.entries.begin(), flags.entries.end(), [&](const LegendEntry& e) { return e.label == expected_share; }));
    // Samples: the scale runs from black at 0 to white at the most any pixel took.
    const ViewLegend samples = view_legend(s, 21, 9, ViewMode::samples);
    REQUIRE(samples.entries.size() == 4);
    CHECK(samples.entries.front().colour == Rgb{{0, 0, 0}});
    CHECK(samples.entries.front().label == "0");
    CHECK(samples.entries.back().colour == Rgb{{1, 1, 1}});
    CHECK(samples.entries.back().label == std::to_string(*std::max_element(s.levels.back().samples.begin(), s.levels.back().samples.end())));
    // Error: white is the full scale, 0.1 of radiance (the view's own test above).
    const ViewLegend error = view_legend(s, 21, 9, ViewMode::error);
    CHECK(error.entries.back().label == ">= 0.1");
    CHECK(view_legend(s, 21, 9, ViewMode::scanout).entries.empty());
}

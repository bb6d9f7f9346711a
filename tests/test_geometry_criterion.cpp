// ALGORITHM.md §9 and §10 in the golden model: the per-pixel aggregates, the Z pyramid against
// a brute force over each support, criterion 4 against hand-made geometry (an object edge, a
// crease, a depth step, a slanted plane that must not fire), levels with N_l = 0, and
// demodulated shading against the plain method where the two must agree.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "hw_model/baselines.hpp"
#include "hw_model/equations.hpp"
#include "hw_model/geometry.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/localization.hpp"
#include "raster/analytic_geometry.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/support.hpp"

using namespace hab;

namespace {

using Surface = std::function<PrimarySample(double film_x, double film_y)>;

// A scene of smooth constant radiance whose geometry is `surface` (radiance 0.5 everywhere, so
// only criterion 4 can localize).
std::unique_ptr<FunctionRenderer> geometry_scene(Surface surface, uint64_t seed = 3) {
    SceneInfo info{"geometry", "a test geometry", 4, 1.0f, 0, 0};
    info.primary_passes = true;
    info.splits_shading = true;
    return std::make_unique<FunctionRenderer>(
        info, make_sampler(SamplerKind::random, seed, 4),
        [](const SampleContext&) {
            ShadedSample s = test::grey(0.5);
            s.reflected = Rgb{{1.0f, 1.0f, 1.0f}};
            return s;
        },
        [surface](const SampleContext& ctx) { return surface(ctx.film_x, ctx.film_y); });
}

PrimarySample hit(float depth, Vec3 normal, int32_t object) {
    PrimarySample s;
    s.depth = depth;
    s.normal = normalized(normal);
    s.object = object;
    s.albedo = Rgb{{0.5f, 0.5f, 0.5f}};
    return s;
}

HierarchicalParams geometry_params(int m, double spp) {
    HierarchicalParams p;
    p.levels = m;
    p.spp = spp;
    p.alpha = 0.3;
    p.n_fail = 4;
    p.geometry_criterion = true;
    p.primary_spp = 4;
    return p;
}

// Points of levels >= 1 whose flag is LOCAL/FAILSAFE with the geometry reason.
std::vector<Pixel> geometry_localized(const Reconstruction& r) {
    std::vector<Pixel> out;
    for (int y = 0; y < r.lattice.padded_height(); ++y) {
        for (int x = 0; x < r.lattice.padded_width(); ++x) {
            if (r.reasons[r.lattice.padded_index({x, y})] & reason_geometry) out.push_back({x, y});
        }
    }
    return out;
}

// The exact aggregate of S_l(p) from its pixels (nmin exact).
ZAggregate brute_force_support(const Lattice& lattice, const std::vector<PixelGeometry>& pixels, Pixel p, int level) {
    const int s = lattice.stride(level);
    std::vector<const PixelGeometry*> support;
    for (int y = std::max(0, p.y - s); y <= std::min(lattice.padded_height() - 1, p.y + s); ++y) {
        for (int x = std::max(0, p.x - s); x <= std::min(lattice.padded_width() - 1, p.x + s); ++x) {
            support.push_back(&pixels[lattice.padded_index({x, y})]);
        }
    }
    return aggregate_pixels(support.data(), static_cast<int>(support.size()));
}

}  // namespace

TEST_CASE("per pixel: depth range, mean 1/z, the normalized normal sum, the common id, means of albedo and emission",
          "[geometry]") {
    PrimarySample a = hit(2.0f, {0, 0, 1}, 3), b = hit(4.0f, {0, 1, 0}, 3);
    b.emission = Rgb{{1.0f, 0.0f, 0.0f}};
    PrimarySample samples[] = {a, b};
    const PixelGeometry g = pixel_geometry(samples, 2);
    CHECK(g.zmin == 2.0f);
    CHECK(g.zmax == 4.0f);
    CHECK(g.iz == Approx(0.375f));
    CHECK(g.normal[1] == Approx(std::sqrt(0.5f)));
    CHECK(g.normal[2] == Approx(std::sqrt(0.5f)));
    CHECK(g.id == 3);
    CHECK(g.emission[0] == 0.5f);
    CHECK(g.emitter_samples == 1);
    CHECK_FALSE(g.only_emitters());

    PrimarySample none;  // hits nothing
    PrimarySample mixed[] = {a, none};
    const PixelGeometry m = pixel_geometry(mixed, 2);
    CHECK(m.id == kMixedObject);
    CHECK(std::isinf(m.zmax));
    CHECK(m.iz == Approx(0.25f));  // 1/z = 0 for the miss
    PrimarySample background[] = {none, none};
    const PixelGeometry bg = pixel_geometry(background, 2);
    CHECK(bg.id == kNoObject);
    CHECK(bg.normal == Vec3{});
}

TEST_CASE("the Z pyramid built bottom-up equals a brute force over each support (nmin a lower bound above level m)",
          "[geometry][pyramid]") {
    // A box in front of a slanted wall: ids, depth steps, creases and background all occur.
    const Surface surface = [](double x, double y) {
        if (x > 30.5) return PrimarySample{};  // nothing
        if (x > 8.3 && x < 17.7 && y > 5.2 && y < 13.9) return hit(2.0f, {0.2f, 0.1f, 1.0f}, 1);
        if (y > 0.6 * x + 4.0) return hit(static_cast<float>(6.0 / (1.0 + 0.01 * x)), {0.0f, 1.0f, 0.3f}, 0);
        return hit(static_cast<float>(5.0 / (1.0 + 0.01 * x + 0.004 * y)), {1.0f, 0.0f, 0.2f}, 0);
    };
    for (const auto& [w, h, m] : {std::tuple{37, 21, 3}, std::tuple{33, 1, 5}, std::tuple{1, 17, 4}, std::tuple{40, 40, 4}}) {
        INFO(w << "x" << h << " m=" << m);
        const Lattice lattice(w, h, m);
        auto renderer = geometry_scene(surface);
        const std::vector<PixelGeometry> pixels = render_primary_passes(*renderer, lattice, 3);
        const ZPyramid z = build_z_pyramid(lattice, pixels);
        for (int l = 1; l <= m; ++l) {
            for (const Pixel& p : lattice.new_points(l)) {
                const ZAggregate built = z.at(lattice, p, l);
                const ZAggregate exact = brute_force_support(lattice, pixels, p, l);
                INFO("level " << l << " point (" << p.x << ", " << p.y << ")");
                REQUIRE(built.izmin == exact.izmin);
                REQUIRE(built.izmax == exact.izmax);
                REQUIRE(built.id == exact.id);
                if (l == m) {
                    REQUIRE(built.nsum == exact.nsum);
                    REQUIRE(built.nmin == exact.nmin);
                } else {
                    // Above level m nsum weighs the pixels the children share more; nmin bounds
                    // n̄ · normalize(nsum) over the support from below.
                    const Vec3 axis = normalized(built.nsum);
                    const int s = lattice.stride(l);
                    float lowest = 1.0f;
                    for (int y = std::max(0, p.y - s); y <= std::min(h - 1, p.y + s); ++y) {
                        for (int x = std::max(0, p.x - s); x <= std::min(w - 1, p.x + s); ++x) {
                            const PixelGeometry& g = pixels[lattice.padded_index({x, y})];
                            if (g.normal != Vec3{}) lowest = std::min(lowest, dot(g.normal, axis));
                        }
                    }
                    REQUIRE(built.nmin <= lowest + 1e-5f);
                }
            }
        }
    }
}

TEST_CASE("criterion 4 fires on an object edge, a crease and a depth step, and never on a slanted plane",
          "[geometry][criterion]") {
    const Lattice lattice(33, 33, 3);
    const HierarchicalParams p = geometry_params(3, 4.0);
    const auto run = [&](Surface surface) {
        auto renderer = geometry_scene(std::move(surface));
        return reconstruct_hierarchical<double>(*renderer, lattice, p);
    };
    const auto parts = [](const Reconstruction& r, int part) { return r.geometry_parts[static_cast<size_t>(part)]; };

    SECTION("a slanted plane (1/z affine in the film, one normal) never fires") {
        const Reconstruction r = run([](double x, double y) {
            return hit(static_cast<float>(1.0 / (0.2 + 0.002 * x + 0.001 * y)), {0.3f, 0.2f, 1.0f}, 0);
        });
        CHECK(geometry_localized(r).empty());
        CHECK(r.primary_samples == 4u * 33u * 33u);
    }
    SECTION("an edge between two objects at the same depth fires part (a) along the edge only") {
        const Reconstruction r = run([](double x, double) { return hit(3.0f, {0, 0, 1}, x < 12.4 ? 0 : 1); });
        const auto localized = geometry_localized(r);
        REQUIRE_FALSE(localized.empty());
        CHECK(parts(r, 0) > 0);
        CHECK(parts(r, 1) + parts(r, 2) + parts(r, 3) == 0);
        for (const Pixel& q : localized) {
            const int s = lattice.stride(lattice.level_of(q));
            CHECK(q.x - s <= 12);
            CHECK(q.x + s >= 12);  // its support holds both objects
        }
    }
    SECTION("a crease of one object (normals 40 degrees apart) fires part (b)") {
        const Reconstruction r = run([](double x, double) {
            return x < 16.5 ? hit(3.0f, {0, 0, 1}, 0) : hit(3.0f, {std::sin(0.7f), 0, std::cos(0.7f)}, 0);
        });
        CHECK(parts(r, 1) > 0);
        CHECK(parts(r, 0) == 0);
        for (const Pixel& q : geometry_localized(r)) CHECK(std::abs(q.x - 16) <= lattice.stride(lattice.level_of(q)));
    }
    SECTION("a depth step of one object (same normal) fires the depth parts (c) or (d)") {
        const Reconstruction r = run([](double x, double) { return hit(x < 20.2 ? 2.0f : 2.5f, {0, 0, 1}, 0); });
        CHECK(parts(r, 2) + parts(r, 3) > 0);
        CHECK(parts(r, 0) + parts(r, 1) == 0);
        CHECK_FALSE(geometry_localized(r).empty());
    }
    SECTION("background alone never fires; an object's silhouette against it does") {
        const Reconstruction r = run([](double x, double y) {
            return (x - 16) * (x - 16) + (y - 16) * (y - 16) < 36 ? hit(3.0f, {0, 0, 1}, 0) : PrimarySample{};
        });
        for (const Pixel& q : geometry_localized(r)) {
            const double d = std::hypot(q.x - 16.0, q.y - 16.0);
            CHECK(std::abs(d - 6.0) <= 1.5 * lattice.stride(lattice.level_of(q)) + 1.0);
        }
        CHECK_FALSE(geometry_localized(r).empty());
    }
}

TEST_CASE("criterion 4 by hand: the parts on one aggregate", "[geometry][criterion]") {
    using namespace equations;
    GeometryInputs g;
    g.support.id = 2;
    g.support.nmin = 1.0f;
    g.support.izmin = 0.5f;
    g.support.izmax = 0.5f;
    g.iz_p = 0.5f;
    g.k = 2;
    g.iz_q[0] = g.iz_q[1] = 0.5f;
    for (float& c : g.iz_corner) c = 0.5f;
    const float cos25 = std::cos(25.0f * 3.14159265f / 180.0f);
    CHECK(geometry_changes(g, cos25, 0.02f) == 0);
    GeometryInputs a = g;
    a.support.id = kMixedObject;
    CHECK(geometry_changes(a, cos25, 0.02f) == geometry_id);
    GeometryInputs b = g;
    b.support.nmin = std::cos(30.0f * 3.14159265f / 180.0f);
    CHECK(geometry_changes(b, cos25, 0.02f) == geometry_normal);
    GeometryInputs c = g;
    c.iz_q[1] = 0.6f;  // the plane predictor says 0.55, 10% off
    CHECK((geometry_changes(c, cos25, 0.02f) & geometry_plane) != 0);
    CHECK(geometry_changes(c, cos25, 0.2f) == 0);
    GeometryInputs d = g;
    d.support.izmax = 0.52f;  // something nearer between the corners
    CHECK(geometry_changes(d, cos25, 0.02f) == geometry_between);
    CHECK(geometry_changes(d, cos25, 0.05f) == 0);
    GeometryInputs background = a;
    background.support.id = kNoObject;
    CHECK(geometry_changes(background, 1.0f, 0.0f) == 0);
}

TEST_CASE("levels with N_l = 0 localize on geometry (FAILSAFE, N_fail samples) and interpolate elsewhere",
          "[geometry][budget]") {
    const Lattice lattice(65, 65, 4);
    HierarchicalParams p = geometry_params(4, 1.0);
    p.alpha = 0.0;
    p.n_fail = 3;
    const auto n = samples_per_level(lattice, p.spp, p.alpha);
    REQUIRE(n[4] == 0);
    auto renderer = geometry_scene([](double x, double) { return hit(3.0f, {0, 0, 1}, x < 30.3 ? 0 : 1); });
    const Reconstruction r = reconstruct_hierarchical<double>(*renderer, lattice, p);
    uint64_t edge = 0, interpolated = 0;
    for (const Pixel& q : lattice.new_points(4)) {
        const size_t i = lattice.padded_index(q);
        if (std::abs(q.x - 30) <= 1) {
            CHECK(r.flags[i] == PointFlag::failsafe);
            CHECK((r.reasons[i] & reason_geometry) != 0);
            CHECK(r.samples[i] == 3u);
            ++edge;
        } else {
            CHECK(r.flags[i] == PointFlag::interpolated);
            ++interpolated;
        }
    }
    CHECK(edge > 0);
    CHECK(interpolated > 0);
    // Off, the same budget interpolates the whole of level 4.
    p.geometry_criterion = false;
    const Reconstruction off = reconstruct_hierarchical<double>(*renderer, lattice, p);
    for (const Pixel& q : lattice.new_points(4)) CHECK(off.flags[lattice.padded_index(q)] == PointFlag::interpolated);
    CHECK(off.primary_samples == 0);
}

TEST_CASE("demodulated with one albedo and no emitter, the hierarchy equals the plain method to rounding", "[demodulate]") {
    // softshadow with every surface of albedo 0.5: Ls = 0.5 D exactly, contrasts are scale
    // free, so with L_max scaled alike the flags agree and the images differ by rounding.
    analytic::SceneGeometry g = analytic::softshadow_geometry();
    for (analytic::Box& b : g.boxes) b.albedo = {0.5, 0.5, 0.5};
    g.ground_albedo = [](double, double) { return analytic::Albedo{0.5, 0.5, 0.5}; };
    SceneInfo info = find_analytic_scene("softshadow").info;
    const auto make = [&] {
        return std::make_unique<FunctionRenderer>(
            info, make_sampler(SamplerKind::sobol, 5, 4), [&g](const SampleContext& c) { return analytic::shade(g, c); },
            [&g](const SampleContext& c) { return analytic::primary(g, c); });
    };
    const Lattice lattice(48, 40, 3);
    HierarchicalParams plain;
    plain.levels = 3;
    plain.spp = 6;
    plain.n_fail = 6;
    plain.radiance_bound = 0.6;
    HierarchicalParams demodulated = plain;
    demodulated.demodulate = true;
    demodulated.radiance_bound = plain.radiance_bound / 0.5;
    auto a = make(), b = make();
    const Reconstruction r_plain = reconstruct_hierarchical<double>(*a, lattice, plain);
    const Reconstruction r_demod = reconstruct_hierarchical<double>(*b, lattice, demodulated);
    REQUIRE(r_demod.demodulated);
    CHECK(r_demod.flags == r_plain.flags);
    CHECK(r_demod.shaded_samples == r_plain.shaded_samples);
    CHECK(r_demod.primary_samples == 4u * static_cast<uint64_t>(lattice.padded_pixels()));
    double worst = 0.0, mean_plain = 0.0, mean_demod = 0.0;
    for (size_t k = 0; k < r_plain.padded.pixels.size(); ++k) {
        for (int c = 0; c < kChannels; ++c) {
            worst = std::max(worst, std::abs(double{r_plain.padded.pixels[k][c]} - r_demod.padded.pixels[k][c]));
            mean_plain += r_plain.padded.pixels[k][c];
            mean_demod += r_demod.padded.pixels[k][c];
        }
    }
    CHECK(worst < 1e-6);                                 // float output rounding
    CHECK(mean_demod == Approx(mean_plain).epsilon(1e-9));  // no bias
    // The hierarchy ran on D = Ls / 0.5.
    CHECK(r_demod.reflected.pixels[100][1] == Approx(2.0 * r_plain.padded.pixels[100][1]).epsilon(1e-5));
}

TEST_CASE("demodulated: points estimated from their own samples output their own mean Ls, predicted points L̄e + ρ̄ D̂",
          "[demodulate]") {
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 2, 4));
    const Lattice lattice(64, 64, 4);
    HierarchicalParams p;
    p.levels = 4;
    p.spp = 4;
    p.n_fail = 4;
    p.demodulate = true;
    p.radiance_bound = renderer->scene().reflected_bound;
    const Reconstruction r = reconstruct_hierarchical<float>(*renderer, lattice, p);
    const auto counts = r.flag_counts();
    REQUIRE(counts[static_cast<size_t>(PointFlag::hierarchical)] > 0);
    REQUIRE(counts[static_cast<size_t>(PointFlag::local)] + counts[static_cast<size_t>(PointFlag::failsafe)] > 0);
    for (const Pixel& q : lattice.lattice_points(4)) {
        const size_t i = lattice.padded_index(q);
        const PixelGeometry& g = r.geometry[i];
        const PointFlag f = r.flags[i];
        if (f == PointFlag::hierarchical || f == PointFlag::interpolated) {
            for (int c = 0; c < kChannels; ++c) {
                REQUIRE(r.padded.at(q.x, q.y)[c] == g.emission[c] + g.albedo[c] * r.reflected.at(q.x, q.y)[c]);
            }
        }
    }
    // An own-sample point's output is its Ls mean: plain Ls = ρ D sample by sample, so on a
    // pixel of one albedo it is ρ̄ times its D estimate (to rounding).
    for (const Pixel& q : lattice.new_points(0)) {
        const size_t i = lattice.padded_index(q);
        if (r.geometry[i].id < 0) continue;
        CHECK(r.padded.at(q.x, q.y)[1] == Approx(r.geometry[i].albedo[1] * r.reflected.at(q.x, q.y)[1]).epsilon(1e-4));
    }
}

TEST_CASE("demodulated accumulation buffer: L̄e + ρ̄ D̄ per pixel from the same primary passes", "[demodulate][baseline]") {
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 2, 4));
    const BaselineResult plain = render_accumulation_buffer(*renderer, 32, 24, 4);
    const BaselineResult demod = render_accumulation_buffer_demodulated(*renderer, 32, 24, 4, 4);
    CHECK(demod.shaded_samples == plain.shaded_samples);
    CHECK(demod.primary_samples == 4u * 32u * 24u);
    double diff = 0.0;
    for (size_t k = 0; k < plain.image.pixels.size(); ++k) diff += std::abs(plain.image.pixels[k][1] - demod.image.pixels[k][1]);
    // Outside the checkerboard the albedo is one per pixel and the two agree to rounding;
    // the products of means differ from the means of products only where the albedo varies.
    CHECK(diff > 0.0);
    CHECK(diff / static_cast<double>(plain.image.pixels.size()) < 0.01);
}

TEST_CASE("bad values for the geometry criterion and demodulation are clear errors", "[geometry][validation]") {
    HierarchicalParams p = geometry_params(3, 4.0);
    p.primary_spp = 0;
    CHECK_THROWS_WITH(validate(p), Catch::Contains("primary-spp"));
    p = geometry_params(3, 4.0);
    p.normal_threshold = -1.0;
    CHECK_THROWS_WITH(validate(p), Catch::Contains("T_n"));
    p.normal_threshold = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(validate(p), Catch::Contains("T_n"));
    p = geometry_params(3, 4.0);
    p.depth_threshold = -0.1;
    CHECK_THROWS_WITH(validate(p), Catch::Contains("T_z"));
    p.depth_threshold = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(validate(p), Catch::Contains("T_z"));
    p = geometry_params(3, 4.0);
    p.n_fail = 0;
    CHECK_THROWS_WITH(validate(p), Catch::Contains("n_fail"));

    // A scene whose shader does not split and gives no primary passes.
    auto plain = test::integrand_renderer([](const SampleContext&) { return test::grey(0.5); });
    const Lattice lattice(17, 17, 2);
    HierarchicalParams d;
    d.levels = 2;
    d.demodulate = true;
    CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*plain, lattice, d), Catch::Contains("primary passes"));
    HierarchicalParams g = geometry_params(2, 4.0);
    CHECK_THROWS_WITH(reconstruct_hierarchical<double>(*plain, lattice, g), Catch::Contains("primary passes"));
    CHECK_THROWS_WITH(render_accumulation_buffer_demodulated(*plain, 8, 8, 2, 2), Catch::Contains("primary passes"));
}

TEST_CASE("criterion 4 on the softshadow scene fires on every pixel whose own samples see two surfaces", "[geometry]") {
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 1, 4));
    const Lattice lattice(96, 96, 4);
    HierarchicalParams p = geometry_params(4, 4.0);
    p.radiance_bound = 1.0;
    const Reconstruction r = reconstruct_hierarchical<double>(*renderer, lattice, p);
    uint64_t edge_pixels = 0;
    for (int l = 1; l <= 4; ++l) {
        for (const Pixel& q : lattice.new_points(l)) {
            const size_t i = lattice.padded_index(q);
            if (r.geometry[i].id != kMixedObject) continue;
            ++edge_pixels;
            INFO("pixel (" << q.x << ", " << q.y << ")");
            CHECK((r.reasons[i] & reason_geometry) != 0);
        }
    }
    CHECK(edge_pixels > 50);
}

// --- The surface predictor (hab's extension of §9; docs/design.md, "Surface prediction") -----

namespace {

equations::SurfaceInputs flat_surface(int32_t id, float iz) {
    equations::SurfaceInputs s;
    s.id_p = id;
    s.normal_p = Vec3{0, 0, 1};
    s.iz_p = iz;
    s.k = 4;
    for (int j = 0; j < 4; ++j) {
        s.id_q[j] = id;
        s.normal_q[j] = Vec3{0, 0, 1};
        s.iz_q[j] = iz;
    }
    return s;
}

SampleStatistics<double> constant_estimate(double v, uint32_t count = 4) {
    SampleStatistics<double> e;
    for (uint32_t i = 0; i < count; ++i) e.add(test::grey(v).radiance);
    return e;
}

}  // namespace

TEST_CASE("the surface predictor's neighbours by hand: p's object, its normal cone, its 1/z", "[geometry][surface]") {
    using namespace equations;
    const float cos25 = std::cos(25.0f * 3.14159265f / 180.0f);
    SurfaceInputs s = flat_surface(1, 0.5f);
    CHECK(same_surface_neighbours(s, cos25, 0.02f) == 0b1111);
    s.id_q[2] = 2;             // another object
    s.id_q[3] = kMixedObject;  // a pixel on the edge
    CHECK(same_surface_neighbours(s, cos25, 0.02f) == 0b0011);
    s.normal_q[1] = Vec3{std::sin(0.7f), 0, std::cos(0.7f)};  // 40 degrees: across a crease
    CHECK(same_surface_neighbours(s, cos25, 0.02f) == 0b0001);
    CHECK(same_surface_neighbours(s, std::cos(45.0f * 3.14159265f / 180.0f), 0.02f) == 0b0011);
    s.iz_q[0] = 0.6f;  // the subset's 1/z is 10% off p's: a step between faces of one object
    CHECK(same_surface_neighbours(s, cos25, 0.02f) == 0);
    CHECK(same_surface_neighbours(s, cos25, 0.25f) == 0b0001);

    SurfaceInputs mixed = flat_surface(1, 0.5f);
    mixed.id_p = kMixedObject;  // p's own pixel sees two surfaces: never predicted
    for (int32_t& id : mixed.id_q) id = kMixedObject;
    CHECK(same_surface_neighbours(mixed, cos25, 0.02f) == 0);

    SurfaceInputs background = flat_surface(kNoObject, 0.0f);  // misses: no normal, no depth
    background.normal_p = Vec3{};
    for (Vec3& n : background.normal_q) n = Vec3{};
    background.id_q[1] = 3;
    CHECK(same_surface_neighbours(background, cos25, 0.02f) == 0b1101);
    SurfaceInputs alone = flat_surface(1, 0.5f);
    for (int32_t& id : alone.id_q) id = 2;  // no neighbour on p's surface
    CHECK(same_surface_neighbours(alone, cos25, 0.02f) == 0);
    SurfaceInputs lit = flat_surface(1, 0.5f);
    lit.emitter_adjacent = true;  // an emitter at most a pixel away: never predicted
    CHECK(same_surface_neighbours(lit, cos25, 0.02f) == 0);

    // emitter_adjacent reads p's pixel and its 8 adjacent ones, clipped to the padded image.
    const Lattice lattice(9, 9, 2);
    std::vector<PixelGeometry> pixels(static_cast<size_t>(lattice.padded_width() * lattice.padded_height()));
    pixels[lattice.padded_index({5, 4})].emitter_samples = 1;
    const auto of = [&](Pixel q) -> const PixelGeometry& { return pixels[lattice.padded_index(q)]; };
    const Neighbours none;
    CHECK(surface_inputs(lattice, Pixel{4, 4}, none, of).emitter_adjacent);
    CHECK(surface_inputs(lattice, Pixel{6, 5}, none, of).emitter_adjacent);
    CHECK_FALSE(surface_inputs(lattice, Pixel{3, 4}, none, of).emitter_adjacent);
    CHECK_FALSE(surface_inputs(lattice, Pixel{0, 0}, none, of).emitter_adjacent);
}

TEST_CASE("decide_point with the surface predictor: one-sided prediction where criterion 4 fires, localized otherwise",
          "[geometry][surface]") {
    const auto constants = decision_constants<double>(RgbT<double>{{0.05, 0.05, 0.05}}, 1.0, 1.0, 10.0, false, 25.0, 0.02);
    equations::GeometryInputs edge;  // p's support holds two objects: criterion 4 (a) fires
    edge.support.id = kMixedObject;
    edge.support.nmin = 1.0f;
    edge.support.izmin = edge.support.izmax = 0.5f;
    edge.iz_p = 0.5f;
    edge.k = 4;
    for (int j = 0; j < 4; ++j) edge.iz_q[j] = edge.iz_corner[j] = 0.5f;
    REQUIRE(equations::geometry_changes(edge, constants.cos_normal_threshold, constants.depth_threshold) != 0);
    equations::SurfaceInputs surface = flat_surface(1, 0.5f);
    surface.id_q[2] = surface.id_q[3] = 2;

    PointInputs<double> in;
    in.k = 4;
    const double values[4] = {0.2, 0.2, 0.8, 0.8};
    for (int j = 0; j < 4; ++j) in.neighbour_values[j] = RgbT<double>{{values[j], values[j], values[j]}};
    in.geometry = &edge;

    SECTION("N_l = 0: predicted from q_1 and q_2 alone") {
        const PointDecision<double> off = decide_point(in, constants);
        CHECK(off.outcome == PointOutcome::localized);
        CHECK(off.reasons == reason_geometry);
        in.surface = &surface;
        const PointDecision<double> on = decide_point(in, constants);
        CHECK(on.outcome == PointOutcome::interpolated);
        CHECK(on.surface_predicted);
        CHECK(on.reasons == reason_none);
        CHECK(on.value[0] == Approx(0.2).margin(1e-15));
        surface.id_p = kMixedObject;  // p on the edge itself: localized as before
        const PointDecision<double> mixed = decide_point(in, constants);
        CHECK(mixed.outcome == PointOutcome::localized);
        CHECK(mixed.reasons == reason_geometry);
        CHECK_FALSE(mixed.surface_predicted);
    }
    SECTION("a one-sided prediction a missed coverage of 1/N_g of the other side would move by more than T1 is not made") {
        in.surface = &surface;
        auto risk = constants;
        risk.undetected_coverage = 0.25;  // N_g = 4
        // 0.2 beside 0.8: a quarter of 0.8 moves p to 0.35, contrast 0.27 > T1 = 0.05
        const PointDecision<double> across = decide_point(in, risk);
        CHECK(across.outcome == PointOutcome::localized);
        CHECK(across.reasons == reason_geometry);
        CHECK_FALSE(across.surface_predicted);
        // 0.2 beside 0.21: 0.2025, contrast 0.006: predicted
        for (int j = 2; j < 4; ++j) in.neighbour_values[j] = RgbT<double>{{0.21, 0.21, 0.21}};
        CHECK(decide_point(in, risk).surface_predicted);
        // a dark side (0) beside a lit one: any coverage is a contrast of 1
        for (int j = 0; j < 2; ++j) in.neighbour_values[j] = RgbT<double>{};
        risk.undetected_coverage = 1.0 / 64.0;
        CHECK_FALSE(decide_point(in, risk).surface_predicted);
        CHECK(equations::one_sided_prediction_risky(RgbT<double>{{0.5, 0.5, 0.5}}, RgbT<double>{{0.6, 0.6, 0.6}}, 0.25,
                                                    RgbT<double>{{0.05, 0.05, 0.05}}) == false);
        CHECK(equations::one_sided_prediction_risky(RgbT<double>{{0.5, 0.5, 0.0}}, RgbT<double>{{0.5, 0.5, 0.1}}, 0.25,
                                                    RgbT<double>{{0.05, 0.05, 0.05}}));  // per channel
    }
    SECTION("N_l > 0: the corrector and criterion 3 read the same subset") {
        in.has_estimates = true;
        in.estimate_p = constant_estimate(0.21);
        for (int j = 0; j < 4; ++j) in.estimate_q[j] = constant_estimate(values[j] + 0.01);
        in.surface = &surface;
        const PointDecision<double> on = decide_point(in, constants);
        CHECK(on.outcome == PointOutcome::hierarchical);
        CHECK(on.surface_predicted);
        CHECK(on.lambda[0] == Approx(0.0).margin(1e-15));  // 0.21 - (0.21 + 0.21) / 2, not 0.21 - 0.51
        CHECK(on.value[0] == Approx(0.2).margin(1e-15));
        // A noisy neighbour on p's surface trips criterion 3: localized, criterion 4 named too.
        in.estimate_q[0].add(test::grey(0.9).radiance);
        const PointDecision<double> noisy = decide_point(in, constants);
        CHECK(noisy.outcome == PointOutcome::localized);
        CHECK((noisy.reasons & reason_inherent_contrast) != 0);
        CHECK((noisy.reasons & reason_geometry) != 0);
        CHECK_FALSE(noisy.surface_predicted);
        // The same noise on a neighbour across the edge is not read.
        in.estimate_q[0] = constant_estimate(0.21);
        in.estimate_q[3].add(test::grey(0.1).radiance);
        CHECK(decide_point(in, constants).outcome == PointOutcome::hierarchical);
    }
    SECTION("every neighbour on p's surface: the plain predictor's value, bit for bit") {
        const equations::SurfaceInputs all = flat_surface(1, 0.5f);
        in.surface = &all;
        const PointDecision<double> on = decide_point(in, constants);
        PointInputs<double> plain = in;
        plain.geometry = nullptr;
        plain.surface = nullptr;
        const PointDecision<double> reference = decide_point(plain, constants);
        CHECK(on.outcome == reference.outcome);
        CHECK(on.value == reference.value);
        CHECK(on.surface_predicted);
    }
}

TEST_CASE("the surface predictor on an edge between two radiances: exact off the edge, fewer points localized",
          "[geometry][surface]") {
    SceneInfo info{"two-radiances", "two objects of constant radiance", 4, 1.0f, 0, 0};
    info.primary_passes = true;
    const auto object_of = [](double x) { return x < 12.4 ? 0 : 1; };
    const auto radiance_of = [](int object) { return object == 0 ? 0.2 : 0.8; };
    FunctionRenderer renderer(
        info, make_sampler(SamplerKind::random, 5, 4),
        [&](const SampleContext& ctx) { return test::grey(radiance_of(object_of(ctx.film_x))); },
        [&](const SampleContext& ctx) { return hit(3.0f, {0, 0, 1}, object_of(ctx.film_x)); });
    const Lattice lattice(33, 33, 3);
    HierarchicalParams p = geometry_params(3, 4.0);
    const Reconstruction off = reconstruct_hierarchical<double>(renderer, lattice, p);
    p.surface_predictor = true;
    const Reconstruction on = reconstruct_hierarchical<double>(renderer, lattice, p);
    CHECK(off.surface_predicted == 0);
    CHECK(on.surface_predicted > 0);
    CHECK(geometry_localized(on).size() + on.surface_predicted == geometry_localized(off).size());
    // The predicted points carry the mark, and only they; never a localized one.
    uint64_t marked = 0;
    for (size_t i = 0; i < on.reasons.size(); ++i) {
        if ((on.reasons[i] & kSurfacePredictedMark) == 0) continue;
        ++marked;
        CHECK(on.reasons[i] == kSurfacePredictedMark);
        CHECK((on.flags[i] == PointFlag::hierarchical || on.flags[i] == PointFlag::interpolated));
    }
    CHECK(marked == on.surface_predicted);
    for (uint8_t reasons : off.reasons) CHECK((reasons & kSurfacePredictedMark) == 0);
    CHECK(on.shaded_samples < off.shaded_samples);
    const Image image = on.cropped();
    int mixed = 0;
    for (int y = 0; y < 33; ++y) {
        for (int x = 0; x < 33; ++x) {
            const PixelGeometry& g = on.geometry[lattice.padded_index({x, y})];
            if (g.id == kMixedObject) {  // the edge's own pixels: localized, their own samples
                ++mixed;
                CHECK((on.reasons[lattice.padded_index({x, y})] & reason_geometry) != 0);
                continue;
            }
            INFO("pixel (" << x << ", " << y << ")");
            CHECK(image.at(x, y)[0] == Approx(radiance_of(g.id)).margin(1e-12));
        }
    }
    CHECK(mixed > 0);
    // Validation: the predictor acts where criterion 4 fires, so it needs it.
    p.geometry_criterion = false;
    CHECK_THROWS_WITH(validate(p), Catch::Contains("surface predictor"));
}

namespace {

// A lit plane (albedo 0.5, D = 0.8) with an emitter (Le = 20) over film x in [10.3, 20.7),
// y in [6.6, 14.2): its edges cut pixels into slivers.
bool in_emitter(double x, double y) { return x >= 10.3 && x < 20.7 && y >= 6.6 && y < 14.2; }

std::unique_ptr<FunctionRenderer> emitter_scene(uint64_t seed = 5) {
    SceneInfo info{"emitter", "a lit plane with an emitter", 4, 20.0f, 0, 0};
    info.primary_passes = true;
    info.splits_shading = true;
    info.reflected_bound = 1.0f;
    return std::make_unique<FunctionRenderer>(
        info, make_sampler(SamplerKind::sobol, seed, 4),
        [](const SampleContext& ctx) {
            const bool e = in_emitter(ctx.film_x, ctx.film_y);
            ShadedSample s = test::grey(e ? 20.0 : 0.4);
            s.reflected = e ? Rgb{} : Rgb{{0.8f, 0.8f, 0.8f}};
            return s;
        },
        [](const SampleContext& ctx) {
            PrimarySample s;
            s.depth = 1.0f;
            s.normal = {0.0f, 0.0f, 1.0f};
            const bool e = in_emitter(ctx.film_x, ctx.film_y);
            s.object = e ? 1 : 0;
            s.albedo = e ? Rgb{} : Rgb{{0.5f, 0.5f, 0.5f}};
            s.emission = e ? Rgb{{20.0f, 20.0f, 20.0f}} : Rgb{};
            return s;
        });
}

}  // namespace

TEST_CASE("emitter edges: the pixels beside an emitter's samples, not the emitter's own", "[demodulate][edges]") {
    const Lattice lattice(8, 8, 2);
    std::vector<PixelGeometry> pixels(static_cast<size_t>(lattice.padded_pixels()));
    for (PixelGeometry& g : pixels) g.samples = 4;
    auto at = [&](int x, int y) -> PixelGeometry& { return pixels[lattice.padded_index({x, y})]; };
    at(4, 4).emitter_samples = 4;  // all emitter: not an edge
    at(5, 4).emitter_samples = 1;  // a sliver: an edge
    at(0, 0).emitter_samples = 4;
    CHECK_FALSE(is_emitter_edge(lattice, pixels, {4, 4}));
    CHECK(is_emitter_edge(lattice, pixels, {5, 4}));
    CHECK(is_emitter_edge(lattice, pixels, {3, 3}));
    CHECK(is_emitter_edge(lattice, pixels, {6, 5}));
    CHECK_FALSE(is_emitter_edge(lattice, pixels, {7, 4}));
    CHECK_FALSE(is_emitter_edge(lattice, pixels, {0, 0}));
    CHECK(is_emitter_edge(lattice, pixels, {1, 1}));
    CHECK_FALSE(is_emitter_edge(lattice, pixels, {2, 2}));
    const std::vector<Pixel> edges = emitter_edge_pixels(lattice, pixels);
    // (0, 0)'s three neighbours; the 4x3 pixels around (4..5, 4) but the all-emitter (4, 4).
    CHECK(edges.size() == 3 + 11);
    CHECK(std::is_sorted(edges.begin(), edges.end(), [](Pixel a, Pixel b) { return a.y != b.y ? a.y < b.y : a.x < b.x; }));
}

TEST_CASE("emitter-edge samples: an edge pixel's emission term from N_e primary samples, unbiased, others unchanged",
          "[demodulate][edges]") {
    auto renderer = emitter_scene();
    const Lattice lattice(32, 24, 2);
    HierarchicalParams p = geometry_params(2, 4);
    p.demodulate = true;
    p.radiance_bound = 1.0;
    const Reconstruction off = reconstruct_hierarchical<double>(*renderer, lattice, p);
    p.emitter_edge_samples = 64;
    const Reconstruction on = reconstruct_hierarchical<double>(*renderer, lattice, p);
    const std::vector<Pixel> edges = emitter_edge_pixels(lattice, on.geometry);
    REQUIRE(!edges.empty());
    CHECK(on.emitter_edge_pixels == edges.size());
    CHECK(on.primary_samples == off.primary_samples + 64u * edges.size());
    CHECK(on.shaded_samples == off.shaded_samples);  // no light samples added
    CHECK(on.flags == off.flags);
    // The emission of an edge pixel by brute force over 64 primary samples: its output is the
    // off output with the emission mean over its own count replaced by the mean over 64.
    PrimaryResult hits;
    renderer->primary(lattice, ShadeRequest{0, 64, PixelSet::list(edges), SampleStream::shared, false}, hits);
    std::vector<char> is_edge(static_cast<size_t>(lattice.padded_pixels()), 0);
    double error_off = 0.0, error_on = 0.0;
    for (size_t k = 0; k < hits.pixels.size(); ++k) {
        const Pixel q = hits.pixels[k];
        const size_t i = lattice.padded_index(q);
        is_edge[i] = 1;
        const PointFlag f = on.flags[i];
        const bool own = f == PointFlag::base || f == PointFlag::local || f == PointFlag::failsafe;
        const uint32_t n = own ? on.samples[i] : 0;
        double all = 0.0, first_n = 0.0;
        for (uint32_t s = 0; s < 64; ++s) {
            all += hits.hits[hits.index(k, s)].emission[0];
            if (s < n) first_n += hits.hits[hits.index(k, s)].emission[0];
        }
        all /= 64.0;
        const double expected = own ? off.padded.at(q.x, q.y)[0] - first_n / n + all
                                    : all + on.geometry[i].albedo[0] * on.reflected.at(q.x, q.y)[0];
        CHECK(on.padded.at(q.x, q.y)[0] == Approx(expected).margin(1e-5));
        // The exact coverage of the emitter by a fine grid: the edge pixels move towards it.
        double covered = 0.0;
        for (int a = 0; a < 64; ++a) {
            for (int b = 0; b < 64; ++b) covered += in_emitter(q.x + (a + 0.5) / 64.0, q.y + (b + 0.5) / 64.0) ? 1.0 : 0.0;
        }
        const double truth = 20.0 * covered / 4096.0 + 0.4 * (1.0 - covered / 4096.0);
        error_off += std::pow(off.padded.at(q.x, q.y)[0] - truth, 2);
        error_on += std::pow(on.padded.at(q.x, q.y)[0] - truth, 2);
    }
    CHECK(error_on < 0.25 * error_off);
    for (int y = 0; y < lattice.padded_height(); ++y) {
        for (int x = 0; x < lattice.padded_width(); ++x) {
            if (!is_edge[lattice.padded_index({x, y})]) REQUIRE(on.padded.at(x, y) == off.padded.at(x, y));
        }
    }
    // Off without demodulation, and clear errors.
    HierarchicalParams plain = p;
    plain.demodulate = false;
    plain.radiance_bound = 20.0;
    CHECK_THROWS_WITH(validate(plain), Catch::Contains("emitter-edge samples need demodulation"));
}

TEST_CASE("the accumulation buffer with emitter-edge samples: the edges corrected, every other pixel the plain one's",
          "[demodulate][edges][baseline]") {
    auto renderer = emitter_scene();
    const BaselineResult plain = render_accumulation_buffer(*renderer, 32, 24, 8);
    const BaselineResult edged = render_accumulation_buffer_with_edges(*renderer, 32, 24, 8, 4, 128);
    CHECK(edged.shaded_samples == plain.shaded_samples);
    const Lattice lattice(32, 24, 0);
    const std::vector<Pixel> edges = emitter_edge_pixels(lattice, render_primary_passes(*renderer, lattice, 4));
    REQUIRE(!edges.empty());
    CHECK(edged.primary_samples == 4u * 32u * 24u + 128u * edges.size());
    PrimaryResult hits;
    renderer->primary(lattice, ShadeRequest{0, 128, PixelSet::list(edges), SampleStream::shared, false}, hits);
    std::vector<char> is_edge(32 * 24, 0);
    for (size_t k = 0; k < hits.pixels.size(); ++k) {
        const Pixel q = hits.pixels[k];
        is_edge[static_cast<size_t>(q.y * 32 + q.x)] = 1;
        double all = 0.0, first = 0.0;
        for (uint32_t s = 0; s < 128; ++s) {
            all += hits.hits[hits.index(k, s)].emission[1];
            if (s < 8) first += hits.hits[hits.index(k, s)].emission[1];
        }
        CHECK(edged.image.at(q.x, q.y)[1] == Approx(plain.image.at(q.x, q.y)[1] - first / 8.0 + all / 128.0).margin(1e-5));
    }
    for (int y = 0; y < 24; ++y) {
        for (int x = 0; x < 32; ++x) {
            if (!is_edge[static_cast<size_t>(y * 32 + x)]) REQUIRE(edged.image.at(x, y) == plain.image.at(x, y));
        }
    }
    const BaselineResult demodulated = render_accumulation_buffer_demodulated(*renderer, 32, 24, 8, 4, 128);
    CHECK(demodulated.primary_samples == edged.primary_samples);
}

TEST_CASE("criterion 3's shared zeros: set aside where p and its neighbours have the same count of all-zero samples",
          "[criterion][zeros]") {
    // A plane under a light half below its horizon: samples 0 and 2 are 0 at every point.
    const auto statistics = [](std::vector<double> samples) {
        SampleStatistics<double> s;
        for (double v : samples) s.add(Rgb{{static_cast<float>(v), static_cast<float>(v), static_cast<float>(v)}});
        return s;
    };
    const SampleStatistics<double> p = statistics({0.0, 0.5, 0.0, 0.6});
    CHECK(p.zeros == 2);
    CHECK(statistics({0.0, 0.0, 0.3}).zeros == 2);
    SampleStatistics<double> one_channel;  // zero in one channel only: not an unlit sample
    one_channel.add(Rgb{{0.0f, 0.2f, 0.2f}});
    CHECK(one_channel.zeros == 0);

    SampleStatistics<double> q[4] = {statistics({0.0, 0.52, 0.0, 0.61}), statistics({0.0, 0.49, 0.0, 0.58}),
                                     statistics({0.0, 0.5, 0.0, 0.6}), statistics({0.0, 0.51, 0.0, 0.59})};
    CHECK(equations::zeros_shared_by_neighbourhood(p, q, 4, 0xF));
    q[3] = statistics({0.0, 0.51, 0.0, 0.0});  // an occluder takes one more sample at q_4: a penumbra
    CHECK_FALSE(equations::zeros_shared_by_neighbourhood(p, q, 4, 0xF));
    CHECK(equations::zeros_shared_by_neighbourhood(p, q, 4, 0x7));  // q_4 not read
    const SampleStatistics<double> lit = statistics({0.4, 0.5, 0.45, 0.6});
    const SampleStatistics<double> lit_q[2] = {lit, lit};
    CHECK_FALSE(equations::zeros_shared_by_neighbourhood(lit, lit_q, 2, 0x3));  // no zeros: criterion 3 as §5

    // decide_point: criterion 3 fires (min 0, max > 0), and the exemption sets it aside.
    auto constants = decision_constants<double>(RgbT<double>{{0.4, 0.3, 0.6}}, 0.8, 2.0, 10.0, false);
    PointInputs<double> in;
    in.k = 4;
    in.has_estimates = true;
    in.estimate_p = p;
    q[3] = statistics({0.0, 0.51, 0.0, 0.59});
    for (int j = 0; j < 4; ++j) {
        in.estimate_q[j] = q[j];
        in.neighbour_values[j] = equations::estimate_value(q[j]);
    }
    const PointDecision<double> plain = decide_point(in, constants);
    CHECK(plain.outcome == PointOutcome::localized);
    CHECK(plain.reasons == reason_inherent_contrast);
    CHECK_FALSE(plain.zeros_exempted);
    constants.shared_zeros = true;
    const PointDecision<double> exempted = decide_point(in, constants);
    CHECK(exempted.outcome == PointOutcome::hierarchical);
    CHECK(exempted.reasons == reason_none);
    CHECK(exempted.zeros_exempted);
    in.estimate_q[1] = statistics({0.0, 0.49, 0.0, 0.0});  // a penumbra at q_2: localized again
    const PointDecision<double> penumbra = decide_point(in, constants);
    CHECK(penumbra.outcome == PointOutcome::localized);
    CHECK((penumbra.reasons & reason_inherent_contrast) != 0);
    CHECK_FALSE(penumbra.zeros_exempted);
}

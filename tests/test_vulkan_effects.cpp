// The accumulation-buffer effects of the Vulkan renderer (depth of field, motion blur, textures,
// several lights, one hierarchy per light), on lavapipe with the validation layer on: every
// renderer ends by requiring that the layer reported nothing. Scenes are built here, in code.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "hw_model/baselines.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/vulkan_camera.hpp"
#include "raster/vulkan_renderer.hpp"
#include "tests/vulkan_support.hpp"
#include "shaders/shared_layout.h"

namespace {

using namespace hab;
using hab::test::require_validation_clean;
using hab::test::same_bits;
using hab::test::shade;
using hab::test::test_options;

// A sampler of `dimensions` coordinates taken from `base`, some of them fixed.
class FixedSampler : public Sampler {
public:
    FixedSampler(std::shared_ptr<const Sampler> base, int dimensions, std::map<int, float> fixed = {})
        : Sampler(base->kind(), base->seed(), dimensions), base_(std::move(base)), fixed_(std::move(fixed)) {}

protected:
    float compute(uint64_t index, int dimension, uint64_t stream) const override {
        const auto it = fixed_.find(dimension);
        return it != fixed_.end() ? it->second : base_->sample(index, dimension, stream);
    }

private:
    std::shared_ptr<const Sampler> base_;
    std::map<int, float> fixed_;
};

std::shared_ptr<const Sampler> sobol(uint64_t seed, int dimensions) {
    return std::shared_ptr<const Sampler>(make_sampler(SamplerKind::sobol, seed, dimensions));
}

void finish(TriangleScene& scene) { scene.info.sample_dimensions = sample_layout(scene).dimensions; }

// --- Scenes -----------------------------------------------------------------------------------

// A quad facing +z (towards the stage camera), uv (0,0) at (x0, y0) and (1,1) at (x1, y1).
void add_quad(TriangleScene& s, double x0, double x1, double y0, double y1, double z, Vec3f albedo, int texture = -1,
              int object = -1) {
    const Vec3f a{x0, y0, z}, b{x1, y0, z}, c{x1, y1, z}, d{x0, y1, z};
    SceneTriangle t1{{a, b, c}, {0, 0, 1}, albedo};
    t1.uv = {Vec2d{0, 0}, Vec2d{1, 0}, Vec2d{1, 1}};
    SceneTriangle t2{{a, c, d}, {0, 0, 1}, albedo};
    t2.uv = {Vec2d{0, 0}, Vec2d{1, 1}, Vec2d{0, 1}};
    for (SceneTriangle* t : {&t1, &t2}) {
        t->texture = texture;
        t->object = object;
        s.triangles.push_back(*t);
    }
}

// The stage: a camera at the origin looking down -z (fov 45°, 64x64), a 1x1 light just behind
// it facing the scene (not seen), and two white quads on black: A far (z = -5, left of the
// image centre), B near (z = -2.5, right of it).
TriangleScene stage() {
    TriangleScene s;
    s.info = SceneInfo{"stage", "test stage", 4, 10.0f, 64, 64};
    s.camera.eye = {0, 0, 0};
    s.camera.forward = {0, 0, -1};
    s.camera.right = {1, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov_degrees = 45.0;
    s.camera.near_clip = 0.01;
    QuadLight l;
    l.corner = {-0.5, -0.5, 0.5};
    l.edge_u = {0, 1, 0};
    l.edge_v = {1, 0, 0};
    l.normal = {0, 0, -1};
    l.radiance = {10, 10, 10};
    s.lights = {l};
    add_quad(s, -1.5, -0.6, -1.0, 1.0, -5.0, {0.8, 0.8, 0.8});  // A: triangles 0, 1
    add_quad(s, 0.3, 0.8, -0.5, 0.5, -2.5, {0.8, 0.8, 0.8});    // B: triangles 2, 3
    finish(s);
    return s;
}

// The Cornell box with a second light: a 0.3 x 0.3 quad under the ceiling at the front left,
// radiance (4, 8, 12), split 2 x 1, with its emitter triangles.
TriangleScene cornell_two_lights() {
    TriangleScene s = make_cornell_box();
    QuadLight q;
    q.corner = {-0.8, 0.99, 0.3};
    q.edge_u = {0.3, 0, 0};
    q.edge_v = {0, 0, 0.3};
    q.normal = {0, -1, 0};
    q.radiance = {4, 8, 12};
    q.splitting_u = 2;
    const Vec3f a = q.corner, b{-0.5, 0.99, 0.3}, c{-0.5, 0.99, 0.6}, d{-0.8, 0.99, 0.6};
    for (const std::array<Vec3f, 3>& p : {std::array<Vec3f, 3>{a, b, c}, std::array<Vec3f, 3>{a, c, d}}) {
        SceneTriangle t{p, {0, -1, 0}, {0.8, 0.8, 0.8}, true};
        t.light = 1;
        s.triangles.push_back(t);
    }
    s.lights.push_back(q);
    finish(s);
    return s;
}

// The small box (triangles 10..21) moving: translated, turned 25° about y, scaled.
AnimatedTransform small_box_motion() {
    AnimatedTransform m;
    m.name = "small-box";
    m.close.translate = {0.15, 0.05, 0.1};
    m.close.degrees = 25.0;
    m.close.scale = {1.1, 0.9, 1.0};
    return m;
}

TriangleScene cornell_moving() {
    TriangleScene s = make_cornell_box();
    s.animated = {small_box_motion()};
    for (size_t k = 10; k < 22; ++k) s.triangles[k].object = 0;
    finish(s);
    return s;
}

Texture checker_texture() {
    Texture t;
    t.source = "checker";
    t.width = 4;
    t.height = 2;
    for (int y = 0; y < 2; ++y) {
        for (int x = 0; x < 4; ++x) {
            t.rgb.push_back(0.1f + 0.2f * static_cast<float>(x));
            t.rgb.push_back(0.2f + 0.6f * static_cast<float>(y));
            t.rgb.push_back((x + y) % 2 == 0 ? 0.9f : 0.3f);
        }
    }
    return t;
}

// The back wall (triangles 4, 5: corners (±1, ±1, -1)) textured, uv = ((x+1)/2, (y+1)/2) · 2.
TriangleScene cornell_textured() {
    TriangleScene s = make_cornell_box();
    s.textures = {checker_texture()};
    for (size_t k = 4; k < 6; ++k) {
        SceneTriangle& t = s.triangles[k];
        t.texture = 0;
        for (size_t c = 0; c < 3; ++c) t.uv[c] = {t.p[c][0] + 1.0, t.p[c][1] + 1.0};
    }
    finish(s);
    return s;
}

TriangleScene cornell_lens() {
    TriangleScene s = make_cornell_box();
    s.camera.aperture_radius = 0.08;
    s.camera.focus_distance = 3.9;  // the boxes' plane; the back wall and the front are blurred
    finish(s);
    return s;
}

// Mean over the samples of one pixel's summed channels.
std::vector<double> pixel_means(const ShadeResult& r) {
    std::vector<double> m(r.pixels.size(), 0.0);
    for (size_t k = 0; k < r.pixels.size(); ++k) {
        for (uint32_t i = r.first_sample; i < r.first_sample + r.sample_count; ++i) {
            const Rgb v = r.radiance[r.index(k, i)];
            m[k] += static_cast<double>(v[0] + v[1] + v[2]) / r.sample_count;
        }
    }
    return m;
}

// Pixels strictly between 10% and 90% of `plateau` among `values`.
int transition_width(const std::vector<double>& values, double plateau) {
    int n = 0;
    for (const double v : values) n += (v > 0.1 * plateau && v < 0.9 * plateau) ? 1 : 0;
    return n;
}

// Raster vs ray-cast (or any two renders of the same entries): shares beyond tolerance.
struct Difference {
    double depth_share = 0, radiance_share = 0, mean_a = 0, mean_b = 0;
};
Difference difference(const ShadeResult& a, const ShadeResult& b, float tolerance = 1e-3f) {
    REQUIRE(a.radiance.size() == b.radiance.size());
    size_t depth_differs = 0, radiance_differs = 0;
    double sum_a = 0, sum_b = 0;
    for (size_t e = 0; e < a.radiance.size(); ++e) {
        if (std::abs(a.depth[e] - b.depth[e]) > 1e-4f * (1.0f + std::abs(b.depth[e]))) ++depth_differs;
        bool close = true;
        for (int c = 0; c < kChannels; ++c) {
            close = close && std::abs(a.radiance[e][c] - b.radiance[e][c]) <= tolerance * (1.0f + b.radiance[e][c]);
            sum_a += a.radiance[e][c];
            sum_b += b.radiance[e][c];
        }
        if (!close) ++radiance_differs;
    }
    const double n = static_cast<double>(a.radiance.size());
    return {static_cast<double>(depth_differs) / n, static_cast<double>(radiance_differs) / n, sum_a / n / 3, sum_b / n / 3};
}

// Entry (k, i) of `part` against the same pixel and sample of a full-resolution `full`.
struct Agreement {
    size_t compared = 0, identical = 0, close = 0, different = 0;
};
Agreement agreement(const Lattice& lattice, const ShadeResult& part, const ShadeResult& full) {
    Agreement a;
    for (size_t k = 0; k < part.pixels.size(); ++k) {
        const size_t f = lattice.padded_index(part.pixels[k]);
        for (uint32_t i = part.first_sample; i < part.first_sample + part.sample_count; ++i) {
            const Rgb u = part.radiance[part.index(k, i)], v = full.radiance[full.index(f, i)];
            const float du = part.depth[part.index(k, i)], dv = full.depth[full.index(f, i)];
            ++a.compared;
            if (u == v && du == dv) {
                ++a.identical;
                continue;
            }
            bool close = std::abs(du - dv) <= 1e-5f * (1.0f + std::abs(dv));
            for (int c = 0; c < kChannels; ++c) close = close && std::abs(u[c] - v[c]) <= 1e-4f * (1.0f + std::abs(v[c]));
            (close ? a.close : a.different) += 1;
        }
    }
    return a;
}

}  // namespace

TEST_CASE("effects: the host's pose and lens functions") {
    AnimatedTransform m;
    m.open.translate = {1, 2, 3};
    m.open.degrees = 10;
    m.open.scale = {1, 2, 3};
    m.close.translate = {3, 2, 1};
    m.close.degrees = 90;
    m.close.scale = {3, 2, 1};
    m.open.axis = {0, 0, 1};
    m.close.axis = {1, 0, 0};  // ignored: the axis is the open pose's
    const RigidPose p = pose_at(m, 0.75);
    CHECK(p.translate == Vec3f{2.5, 2, 1.5});
    CHECK(p.degrees == 70.0);
    CHECK(p.scale == Vec3f{2.5, 2, 1.5});
    CHECK(p.axis == Vec3f{0, 0, 1});
    RigidPose quarter;
    quarter.axis = {0, 0, 1};
    quarter.degrees = 90;
    quarter.scale = {2, 1, 1};
    quarter.translate = {0, 0, 5};
    const Vec3f x = apply_pose(quarter, {1, 0, 0});  // scale to (2,0,0), turn to (0,2,0), move
    CHECK(x[0] == Approx(0).margin(1e-12));
    CHECK(x[1] == Approx(2));
    CHECK(x[2] == Approx(5));
    const Vec3f n = apply_pose_to_normal(quarter, {1, 1, 0});  // (1/2, 1, 0) turned: (-1, 1/2, 0)/|.|
    CHECK(n[0] == Approx(-1 / std::sqrt(1.25)));
    CHECK(n[1] == Approx(0.5 / std::sqrt(1.25)));
    // The concentric mapping covers the unit disk, centre to centre and corners to the rim.
    CHECK(concentric_disk(0.5, 0.5) == Vec2d{0, 0});
    const Vec2d corner = concentric_disk(1.0, 0.5);
    CHECK(corner[0] == Approx(1));
    CHECK(corner[1] == Approx(0).margin(1e-12));
    std::mt19937 rng(3);
    for (int k = 0; k < 1000; ++k) {
        const Vec2d d = concentric_disk(std::ldexp(static_cast<double>(rng()), -32), std::ldexp(static_cast<double>(rng()), -32));
        CHECK(d[0] * d[0] + d[1] * d[1] <= 1.0 + 1e-12);
    }
}

TEST_CASE("effects: each dimension only when the scene needs it, the sampler must have exactly them") {
    CHECK(sample_layout(make_cornell_box()).dimensions == 4);
    CHECK(sample_layout(cornell_lens()).dimensions == 6);
    CHECK(sample_layout(cornell_moving()).dimensions == 5);
    CHECK(sample_layout(cornell_moving()).time == 4);
    CHECK(sample_layout(cornell_textured()).dimensions == 4);
    CHECK(sample_layout(cornell_two_lights()).dimensions == 4);
    // A static pinhole scene refuses a time dimension, a moving one needs it.
    CHECK_THROWS_WITH(VulkanRenderer(make_cornell_box(), sobol(1, 5), test_options()),
                      Catch::Contains("needs 4 sample dimensions (2 pixel + 2 light) but the sampler has 5"));
    CHECK_THROWS_WITH(VulkanRenderer(cornell_moving(), sobol(1, 4), test_options()),
                      Catch::Contains("needs 5 sample dimensions (2 pixel + 2 light + 1 time) but the sampler has 4"));
    TriangleScene lens = cornell_lens();
    lens.info.sample_dimensions = 4;
    CHECK_THROWS_WITH(VulkanRenderer(lens, sobol(1, 4), test_options()),
                      Catch::Contains("declares 4 sample dimensions but needs 6 sample dimensions (2 pixel + 2 light + 2 lens)"));
    // Limits are errors naming them.
    TriangleScene many = make_cornell_box();
    many.lights.assign(HAB_MAX_LIGHTS + 1, many.lights[0]);
    CHECK_THROWS_WITH(VulkanRenderer(many, sobol(1, 4), test_options()), Catch::Contains("HAB_MAX_LIGHTS"));
    TriangleScene samples = make_cornell_box();
    samples.lights.assign(3, samples.lights[0]);
    for (QuadLight& l : samples.lights) l.splitting_u = l.splitting_v = 4;
    CHECK_THROWS_WITH(VulkanRenderer(samples, sobol(1, 4), test_options()), Catch::Contains("HAB_MAX_LIGHT_SAMPLES"));
    TriangleScene objects = cornell_moving();
    objects.animated.assign(HAB_MAX_OBJECTS + 1, small_box_motion());
    CHECK_THROWS_WITH(VulkanRenderer(objects, sobol(1, 5), test_options()), Catch::Contains("HAB_MAX_OBJECTS"));
    TriangleScene flat = cornell_moving();
    flat.animated[0].close.scale = {1, 0, 1};
    CHECK_THROWS_WITH(VulkanRenderer(flat, sobol(1, 5), test_options()), Catch::Contains("non-zero"));
    TriangleScene bad_texture = cornell_textured();
    bad_texture.triangles[4].texture = 1;
    CHECK_THROWS_WITH(VulkanRenderer(bad_texture, sobol(1, 4), test_options()), Catch::Contains("texture 1 of 1"));
    TriangleScene moving_light = cornell_moving();
    moving_light.triangles.back().object = 0;
    CHECK_THROWS_WITH(VulkanRenderer(moving_light, sobol(1, 5), test_options()), Catch::Contains("lights do not move"));
    TriangleScene no_focus = cornell_lens();
    no_focus.camera.focus_distance = 0;
    CHECK_THROWS_WITH(VulkanRenderer(no_focus, sobol(1, 6), test_options()), Catch::Contains("focus distance"));
}

TEST_CASE("effects: depth of field with aperture 0 is the pinhole render, bit for bit") {
    TriangleScene closed = make_cornell_box();
    closed.camera.aperture_radius = 0.0;
    closed.camera.focus_distance = 2.0;  // ignored without an aperture
    finish(closed);
    REQUIRE(closed.info.sample_dimensions == 4);
    VulkanRenderer a(closed, sobol(5, 4), test_options());
    VulkanRenderer b(make_cornell_box(), sobol(5, 4), test_options());
    const Lattice lattice(24, 20, 2);
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        CHECK(same_bits(shade(a, lattice, PixelSet::lattice_level(2), 0, 5, stream),
                        shade(b, lattice, PixelSet::lattice_level(2), 0, 5, stream)));
    }
    require_validation_clean(a);
    require_validation_clean(b);
}

TEST_CASE("effects: with an open lens the focus plane stays sharp and the rest blurs") {
    // Stage: A at z = -5 (focused), B at z = -2.5. Lens radius 0.3: B's circle of confusion has
    // a radius of 0.3 (1/2.5 - 1/5) / tan(22.5°) · 32 = 4.6 pixels. Row 32 crosses A's right
    // edge (film x 22.7) and B's left edge (film x 41.3); 64 passes.
    TriangleScene pinhole = stage();
    TriangleScene lens = stage();
    lens.camera.aperture_radius = 0.3;
    lens.camera.focus_distance = 5.0;
    finish(lens);
    REQUIRE(lens.info.sample_dimensions == 6);
    const Lattice lattice(64, 64, 0);
    std::vector<Pixel> row;
    for (int x = 0; x < 64; ++x) row.push_back({x, 32});
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        VulkanRenderer rp(pinhole, sobol(2, 4), test_options());
        VulkanRenderer rl(lens, sobol(2, 6), test_options());
        const std::vector<double> p = pixel_means(shade(rp, lattice, PixelSet::list(row), 0, 64, stream));
        const std::vector<double> l = pixel_means(shade(rl, lattice, PixelSet::list(row), 0, 64, stream));
        const auto slice = [](const std::vector<double>& v, int x0, int x1) {
            return std::vector<double>(v.begin() + x0, v.begin() + x1);
        };
        const int a_pinhole = transition_width(slice(p, 14, 33), p[14]);
        const int a_lens = transition_width(slice(l, 14, 33), l[14]);
        const int b_pinhole = transition_width(slice(p, 33, 52), p[51]);
        const int b_lens = transition_width(slice(l, 33, 52), l[51]);
        INFO((stream == SampleStream::shared ? "raster" : "ray-cast")
             << ": edge widths (pixels between 10% and 90%): A (in focus) " << a_pinhole << " pinhole, " << a_lens
             << " lens; B (off focus) " << b_pinhole << " pinhole, " << b_lens << " lens");
        CHECK(a_pinhole <= 1);
        CHECK(a_lens <= 1);  // the focus plane: every lens point sees it at the same film point
        CHECK(b_pinhole <= 1);
        CHECK(b_lens >= 5);  // measured 7
        CHECK(b_lens <= 9);
        // The focus plane is where the pinhole sees it: A's pixels agree (away from B's blur).
        for (int x = 14; x < 30; ++x) CHECK(l[static_cast<size_t>(x)] == Approx(p[static_cast<size_t>(x)]).epsilon(0.02).margin(1e-3));
        require_validation_clean(rp);
        require_validation_clean(rl);
    }
}

TEST_CASE("effects: depth of field: lattice and pixel-list passes equal the same pixels of a full pass") {
    // A lattice pass is another rasterization (of a target of another resolution): at a sample
    // on an edge it may see another triangle, so there only the tolerance (the value given the
    // triangle comes from the pixel's view ray and the pass's lens point: the same bits).
    const TriangleScene scene = cornell_lens();
    VulkanRenderer r(scene, sobol(7, 6), test_options());
    const Lattice lattice(40, 24, 3);
    const ShadeResult full = shade(r, lattice, PixelSet::lattice_level(lattice.levels()), 3, 7);
    for (int level = 0; level < lattice.levels(); ++level) {
        const ShadeResult part = shade(r, lattice, PixelSet::lattice_level(level), 3, 7);
        const Agreement a = agreement(lattice, part, full);
        INFO("level " << level << ": " << a.compared << " entries, " << a.identical << " identical, " << a.close
                      << " within tolerance, " << a.different << " different");
        CHECK(a.different * 500 <= a.compared);
        CHECK(a.identical * 100 >= a.compared * 99);
    }
    std::mt19937 rng(5);
    std::vector<Pixel> pixels;
    for (int k = 0; k < 60; ++k) {
        pixels.push_back({static_cast<int32_t>(rng() % 41), static_cast<int32_t>(rng() % 25)});
    }
    // A pixel list is a scissored, masked region of the full pass (the same projection, lens
    // point and pass constants): bit for bit.
    const ShadeResult list = shade(r, lattice, PixelSet::list(pixels), 3, 7);
    const Agreement a = agreement(lattice, list, full);
    INFO("list: " << a.compared << " entries, " << a.identical << " identical, " << a.different << " different");
    CHECK(a.identical == a.compared);
    // Ray-cast passes: the pixel's own t_i, whatever the target: identical.
    const ShadeResult full_pp = shade(r, lattice, PixelSet::lattice_level(lattice.levels()), 0, 3, SampleStream::per_pixel);
    const ShadeResult list_pp = shade(r, lattice, PixelSet::list(pixels), 0, 3, SampleStream::per_pixel);
    const Agreement b = agreement(lattice, list_pp, full_pp);
    CHECK(b.identical == b.compared);
    require_validation_clean(r);
}

namespace {

// Depth of field, motion, a texture and two lights at once.
TriangleScene cornell_everything() {
    TriangleScene everything = cornell_two_lights();
    everything.camera.aperture_radius = 0.05;
    everything.camera.focus_distance = 3.9;
    everything.animated = {small_box_motion()};
    for (size_t k = 10; k < 22; ++k) everything.triangles[k].object = 0;
    everything.textures = {checker_texture()};
    for (size_t k = 4; k < 6; ++k) {
        everything.triangles[k].texture = 0;
        for (size_t c = 0; c < 3; ++c) {
            everything.triangles[k].uv[c] = {everything.triangles[k].p[c][0] + 1.0, everything.triangles[k].p[c][1] + 1.0};
        }
    }
    finish(everything);
    return everything;
}

}  // namespace

TEST_CASE("effects: pixel-list passes are bit-identical to the whole pass for DOF, motion, textures and lights") {
    // Whatever the list and its bounding box: the region of the full-resolution pass, with its
    // projection, lens point, time and light samples; raster and ray-cast, both streams.
    struct Case {
        const char* name;
        TriangleScene scene;
    };
    const std::vector<Case> cases = {{"dof", cornell_lens()},
                                     {"motion", cornell_moving()},
                                     {"texture", cornell_textured()},
                                     {"two lights", cornell_two_lights()},
                                     {"all four", cornell_everything()}};
    const Lattice lattice(40, 24, 3);  // padded 41 x 25
    std::mt19937 rng(9);
    std::vector<Pixel> scattered;
    for (int k = 0; k < 50; ++k) scattered.push_back({static_cast<int32_t>(rng() % 41), static_cast<int32_t>(rng() % 25)});
    std::vector<Pixel> block;
    for (int y = 3; y < 9; ++y) {
        for (int x = 12; x < 20; ++x) block.push_back({x, y});
    }
    const std::vector<std::vector<Pixel>> lists = {scattered, block, {{40, 24}}, {{17, 11}, {18, 11}},
                                                   lattice.new_points(3)};
    for (const Case& c : cases) {
        for (const bool raycast : {false, true}) {
            VulkanRendererOptions o = test_options();
            o.raycast_shared_stream = raycast;
            VulkanRenderer r(c.scene, sobol(7, c.scene.info.sample_dimensions), o);
            for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
                if (raycast && stream == SampleStream::per_pixel) continue;  // the same passes as without
                const ShadeResult full = shade(r, lattice, PixelSet::lattice_level(lattice.levels()), 1, 5, stream);
                for (size_t n = 0; n < lists.size(); ++n) {
                    const ShadeResult list = shade(r, lattice, PixelSet::list(lists[n]), 1, 5, stream);
                    const Agreement a = agreement(lattice, list, full);
                    INFO(c.name << (raycast ? ", ray-cast" : ", raster")
                                << (stream == SampleStream::shared ? ", shared" : ", per pixel") << ", list " << n << ": "
                                << a.compared << " entries, " << a.identical << " identical");
                    CHECK(a.identical == a.compared);
                    CHECK(a.compared == lists[n].size() * 4);
                }
            }
            require_validation_clean(r);
        }
    }
}

TEST_CASE("effects: the raster pass agrees with the ray-cast pass for DOF, motion, textures and two lights") {
    // The same shared t_i through both passes, 64x64, 16 samples, 256^2 shadow faces. As for the
    // plain Cornell box (tests/test_vulkan_renderer.cpp) they differ at edges (here also each
    // pass's lens point and pose, computed in double on the host or in float per pixel) and at
    // shadow-map boundaries.
    struct Case {
        const char* name;
        TriangleScene scene;
    };
    const TriangleScene everything = cornell_everything();
    REQUIRE(everything.info.sample_dimensions == 7);
    std::vector<Case> cases = {{"dof", cornell_lens()},
                               {"motion", cornell_moving()},
                               {"texture", cornell_textured()},
                               {"two lights", cornell_two_lights()},
                               {"all four", everything}};
    const Lattice lattice(64, 64, 0);
    for (const Case& c : cases) {
        VulkanRendererOptions o = test_options();
        VulkanRenderer raster(c.scene, sobol(7, c.scene.info.sample_dimensions), o);
        o.raycast_shared_stream = true;
        VulkanRenderer ray(c.scene, sobol(7, c.scene.info.sample_dimensions), o);
        const ShadeResult a = shade(raster, lattice, PixelSet::lattice_level(0), 0, 16);
        const ShadeResult b = shade(ray, lattice, PixelSet::lattice_level(0), 0, 16);
        const Difference d = difference(a, b);
        INFO(c.name << ": depth differs " << d.depth_share << ", radiance differs " << d.radiance_share << ", mean "
                    << d.mean_a << " vs " << d.mean_b);
        // Measured (lavapipe): depth / radiance shares dof 9.9e-4 / 1.9e-3, motion 3.1e-5 / 7.6e-4,
        // texture 4.6e-5 / 8.5e-4, two lights 4.6e-5 / 2.2e-3, all four 6.1e-5 / 2.1e-3.
        CHECK(d.depth_share < 2e-3);
        CHECK(d.radiance_share < 1e-2);
        CHECK(std::abs(d.mean_a - d.mean_b) / d.mean_b < 0.005);
        require_validation_clean(raster);
        require_validation_clean(ray);
    }
}

TEST_CASE("effects: motion with tau fixed per pass equals the static scene with the object at that pose") {
    // tau = 0.37 for every pass against the small box placed on the host at pose_at(motion,
    // 0.37): the GPU's pose (float) and the host's (double) agree but for edge samples.
    const float tau = 0.37f;
    const auto base = sobol(9, 5);
    TriangleScene moving = cornell_moving();
    TriangleScene placed = make_cornell_box();
    const RigidPose pose = pose_at(moving.animated[0], static_cast<double>(tau));
    for (size_t k = 10; k < 22; ++k) {
        SceneTriangle& t = placed.triangles[k];
        for (Vec3f& p : t.p) p = apply_pose(pose, p);
        t.normal = apply_pose_to_normal(pose, t.normal);
    }
    const Lattice lattice(48, 48, 0);
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        VulkanRenderer a(moving, std::make_shared<FixedSampler>(base, 5, std::map<int, float>{{4, tau}}), test_options());
        VulkanRenderer b(placed, std::make_shared<FixedSampler>(base, 4), test_options());
        const ShadeResult ra = shade(a, lattice, PixelSet::lattice_level(0), 0, 8, stream);
        const ShadeResult rb = shade(b, lattice, PixelSet::lattice_level(0), 0, 8, stream);
        const Difference d = difference(ra, rb, 1e-4f);
        INFO((stream == SampleStream::shared ? "raster" : "ray-cast") << ": depth differs " << d.depth_share
                                                                      << ", radiance differs " << d.radiance_share);
        CHECK(d.depth_share < 1e-3);
        CHECK(d.radiance_share < 3e-3);
        // ...and it did move: tau = 0 is another image.
        VulkanRenderer c(moving, std::make_shared<FixedSampler>(base, 5, std::map<int, float>{{4, 0.0f}}), test_options());
        const Difference moved = difference(shade(c, lattice, PixelSet::lattice_level(0), 0, 8, stream), rb, 1e-4f);
        CHECK(moved.depth_share > 0.01);
        require_validation_clean(a);
        require_validation_clean(b);
        require_validation_clean(c);
    }
}

TEST_CASE("effects: averaged over the shutter, motion blurs along the motion only") {
    // B moves +0.4 in x over the shutter: 0.4 / (2.5 tan 22.5°) · 32 = 12.4 pixels at z = -2.5.
    TriangleScene s = stage();
    AnimatedTransform m;
    m.name = "B";
    m.close.translate = {0.4, 0, 0};
    s.animated = {m};
    s.triangles[2].object = s.triangles[3].object = 0;
    finish(s);
    REQUIRE(s.info.sample_dimensions == 5);
    const Lattice lattice(64, 64, 0);
    std::vector<Pixel> row, column;
    for (int k = 0; k < 64; ++k) {
        row.push_back({k, 32});
        column.push_back({55, k});  // covered by B all the shutter long, between its top and bottom edges
    }
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        VulkanRenderer r(s, sobol(4, 5), test_options());
        const std::vector<double> h = pixel_means(shade(r, lattice, PixelSet::list(row), 0, 64, stream));
        const std::vector<double> v = pixel_means(shade(r, lattice, PixelSet::list(column), 0, 64, stream));
        const int along = transition_width(std::vector<double>(h.begin() + 33, h.begin() + 64), h[58]);
        const int across = transition_width(std::vector<double>(v.begin(), v.begin() + 32), v[32]);
        INFO((stream == SampleStream::shared ? "raster" : "ray-cast") << ": edge width along the motion " << along
                                                                      << " px, across it " << across << " px");
        CHECK(along >= 8);  // a ramp of 12.4 pixels: about 10 between 10% and 90%
        CHECK(along <= 16);  // measured 13
        CHECK(across <= 1);
        require_validation_clean(r);
    }
}

TEST_CASE("effects: textures: the texel pattern at the right pixels, bilinear between texels") {
    // A (z = -5, x in [-1.5, -0.6], y in [-1, 1]) textured with a 4 x 2 pattern repeated 1.5 x
    // 1.25 times, seen at pixel centres with one fixed light sample: textured / untextured is
    // the bilinear lookup at the pixel's (u, v), computed here independently.
    TriangleScene plain = stage();
    TriangleScene textured = stage();
    textured.textures = {checker_texture()};
    const double su = 1.5, sv = 1.25;
    for (size_t k = 0; k < 2; ++k) {
        textured.triangles[k].texture = 0;
        for (Vec2d& uv : textured.triangles[k].uv) uv = {uv[0] * su, uv[1] * sv};
    }
    const Texture tex = checker_texture();
    const auto texel = [&](int x, int y, int c) {
        x = ((x % tex.width) + tex.width) % tex.width;
        y = ((y % tex.height) + tex.height) % tex.height;
        return static_cast<double>(tex.rgb[static_cast<size_t>((y * tex.width + x) * 3 + c)]);
    };
    const auto bilinear = [&](double u, double v, int c) {
        const double x = u * tex.width - 0.5, y = (1.0 - v) * tex.height - 0.5;
        const double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
        const int i = static_cast<int>(x0), j = static_cast<int>(y0);
        return (1 - fy) * ((1 - fx) * texel(i, j, c) + fx * texel(i + 1, j, c)) +
               fy * ((1 - fx) * texel(i, j + 1, c) + fx * texel(i + 1, j + 1, c));
    };
    const auto base = sobol(1, 4);
    const std::map<int, float> centred{{0, 0.5f}, {1, 0.5f}, {2, 0.5f}, {3, 0.5f}};
    const Lattice lattice(64, 64, 0);
    const double tan_half = std::tan(22.5 * std::numbers::pi / 180.0);
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        VulkanRenderer rp(plain, std::make_shared<FixedSampler>(base, 4, centred), test_options());
        VulkanRenderer rt(textured, std::make_shared<FixedSampler>(base, 4, centred), test_options());
        const ShadeResult p = shade(rp, lattice, PixelSet::lattice_level(0), 0, 1, stream);
        const ShadeResult t = shade(rt, lattice, PixelSet::lattice_level(0), 0, 1, stream);
        size_t checked = 0, texel_centres = 0;
        double worst = 0;
        for (size_t k = 0; k < p.pixels.size(); ++k) {
            const double fx = p.pixels[k].x + 0.5, fy = p.pixels[k].y + 0.5;
            const double x = 5.0 * (2.0 * fx / 64.0 - 1.0) * tan_half, y = -5.0 * (2.0 * fy / 64.0 - 1.0) * tan_half;
            const double u = (x + 1.5) / 0.9, v = (y + 1.0) / 2.0;
            if (u < 0.01 || u > 0.99 || v < 0.01 || v > 0.99) continue;
            ++checked;
            for (int c = 0; c < kChannels; ++c) {
                const double want = bilinear(u * su, v * sv, c) * p.radiance[k][c];
                worst = std::max(worst, std::abs(t.radiance[k][c] - want) / p.radiance[k][c]);
            }
            // Near a texel centre (within 0.05 texels; neighbours differ by at most 0.6) the value
            // is that texel's own, within 0.05.
            const double cx = u * su * tex.width - 0.5, cy = (1.0 - v * sv) * tex.height - 0.5;
            if (std::abs(cx - std::round(cx)) < 0.05 && std::abs(cy - std::round(cy)) < 0.05) {
                ++texel_centres;
                for (int c = 0; c < kChannels; ++c) {
                    CHECK(t.radiance[k][c] / p.radiance[k][c] ==
                          Approx(texel(static_cast<int>(std::round(cx)), static_cast<int>(std::round(cy)), c)).margin(0.05));
                }
            }
        }
        INFO((stream == SampleStream::shared ? "raster" : "ray-cast") << ": " << checked << " pixels, worst relative error "
                                                                      << worst << ", " << texel_centres << " near texel centres");
        CHECK(checked > 150);
        CHECK(texel_centres >= 2);
        CHECK(worst < 2e-3);  // float uv interpolation against double here
        require_validation_clean(rp);
        require_validation_clean(rt);
    }
}

TEST_CASE("effects: two lights: the image is the sum of the single-light images, cubes counted per light") {
    const TriangleScene scene = cornell_two_lights();
    const Lattice lattice(40, 40, 1);
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        VulkanRenderer r(scene, sobol(3, 4), test_options());
        REQUIRE(r.light_count() == 2);
        const ShadeResult all = shade(r, lattice, PixelSet::lattice_level(1), 0, 6, stream);
        const bool raster = stream == SampleStream::shared;
        CHECK(r.stats().shadow_passes_per_light == std::vector<uint64_t>{raster ? 6u : 0u, raster ? 12u : 0u});
        VulkanLightRenderer l0(r, 0), l1(r, 1);
        const ShadeResult a = shade(l0, lattice, PixelSet::lattice_level(1), 0, 6, stream);
        CHECK(r.stats().shadow_passes_per_light == std::vector<uint64_t>{raster ? 12u : 0u, raster ? 12u : 0u});
        const ShadeResult b = shade(l1, lattice, PixelSet::lattice_level(1), 0, 6, stream);
        CHECK(r.stats().shadow_passes_per_light == std::vector<uint64_t>{raster ? 12u : 0u, raster ? 24u : 0u});
        size_t off = 0, lit_by_both = 0, emitter1_seen = 0;
        const Rgb le1{4, 8, 12};
        for (size_t e = 0; e < all.radiance.size(); ++e) {
            for (int c = 0; c < kChannels; ++c) {
                if (std::abs(all.radiance[e][c] - (a.radiance[e][c] + b.radiance[e][c])) > 1e-5f * (1.0f + all.radiance[e][c])) ++off;
            }
            CHECK(a.depth[e] == all.depth[e]);
            lit_by_both += (a.radiance[e][0] > 0 && b.radiance[e][0] > 0) ? 1 : 0;
            if (b.radiance[e] == le1) {
                ++emitter1_seen;
                CHECK(a.radiance[e] == Rgb{});  // a light's emitter belongs to its own integral
            }
        }
        INFO((raster ? "raster" : "ray-cast") << ": " << off << " values off, " << lit_by_both << " lit by both, "
                                              << emitter1_seen << " see light 1");
        CHECK(off == 0);
        CHECK(lit_by_both * 2 > all.radiance.size());
        CHECK(emitter1_seen > 0);
        CHECK_THROWS_WITH(VulkanLightRenderer(r, 2), Catch::Contains("no light 2"));
        require_validation_clean(r);
    }
}

TEST_CASE("effects: one hierarchy per light: the image is the sum, localizations counted per light") {
    // ALGORITHM.md §7 through the CLI's combination (cli::sum_per_light): the per-light
    // reconstructions differ in what they localize; the sum of their images, flags and costs is
    // what `hab render --hierarchy per-light` reports. The accumulation buffer is linear, so per
    // light it sums to the all-lights image.
    const TriangleScene scene = cornell_two_lights();
    VulkanRenderer r(scene, sobol(3, 4), test_options());
    const Lattice lattice(33, 33, 3);
    HierarchicalParams params;
    params.spp = 4;
    params.levels = 3;
    params.radiance_bound = 18.387;
    std::vector<Reconstruction> per_light;
    for (int j = 0; j < r.light_count(); ++j) {
        VulkanLightRenderer light(r, j);
        per_light.push_back(reconstruct_hierarchical<double>(light, lattice, params));
    }
    const cli::PerLightSum sum = cli::sum_per_light(per_light);
    const Image i0 = per_light[0].cropped(), i1 = per_light[1].cropped();
    REQUIRE(sum.image.width == 33);
    for (size_t k = 0; k < sum.image.pixels.size(); ++k) {
        for (int c = 0; c < kChannels; ++c) CHECK(sum.image.pixels[k][c] == i0.pixels[k][c] + i1.pixels[k][c]);
    }
    CHECK(sum.shaded_samples == per_light[0].shaded_samples + per_light[1].shaded_samples);
    const auto f0 = per_light[0].flag_counts(), f1 = per_light[1].flag_counts();
    for (int f = 0; f < kPointFlagCount; ++f) CHECK(sum.flags[static_cast<size_t>(f)] == f0[static_cast<size_t>(f)] + f1[static_cast<size_t>(f)]);
    const auto localized = [](const std::array<uint64_t, kPointFlagCount>& f) {
        return f[static_cast<size_t>(PointFlag::local)] + f[static_cast<size_t>(PointFlag::failsafe)];
    };
    INFO("localized points: light 0 " << localized(f0) << ", light 1 " << localized(f1));
    CHECK(localized(f0) > 0);
    CHECK(localized(f1) > 0);
    CHECK(per_light[0].flags != per_light[1].flags);  // each light localizes its own edges and shadows
    CHECK(sum.per_light_localized == std::vector<uint64_t>{localized(f0), localized(f1)});

    // The accumulation buffer per light sums to the all-lights one.
    VulkanLightRenderer l0(r, 0), l1(r, 1);
    const BaselineResult all = render_accumulation_buffer(r, 20, 20, 4);
    const BaselineResult a = render_accumulation_buffer(l0, 20, 20, 4);
    const BaselineResult b = render_accumulation_buffer(l1, 20, 20, 4);
    for (size_t k = 0; k < all.image.pixels.size(); ++k) {
        for (int c = 0; c < kChannels; ++c) {
            CHECK(all.image.pixels[k][c] == Approx(a.image.pixels[k][c] + b.image.pixels[k][c]).epsilon(1e-5).margin(1e-6));
        }
    }
    require_validation_clean(r);
}

TEST_CASE("effects: renders with every effect are bit-identical run to run") {
    TriangleScene s = cornell_two_lights();
    s.camera.aperture_radius = 0.05;
    s.camera.focus_distance = 3.0;
    s.animated = {small_box_motion()};
    for (size_t k = 10; k < 22; ++k) s.triangles[k].object = 0;
    finish(s);
    const Lattice lattice(25, 25, 2);
    std::vector<ShadeResult> runs[2];
    for (auto& results : runs) {
        VulkanRenderer r(s, sobol(8, s.info.sample_dimensions), test_options());
        results.push_back(shade(r, lattice, PixelSet::lattice_level(2), 0, 6));
        results.push_back(shade(r, lattice, PixelSet::list({{1, 2}, {20, 21}}), 3, 9));
        results.push_back(shade(r, lattice, PixelSet::lattice_level(1), 0, 4, SampleStream::per_pixel));
        require_validation_clean(r);
    }
    for (size_t k = 0; k < runs[0].size(); ++k) CHECK(same_bits(runs[0][k], runs[1][k]));
}

TEST_CASE("effects: hab render --hierarchy: per light by default with several lights, one light is the same image") {
    // In process, parsed as the command line is. The built-in Cornell box has one light: per
    // light it is one hierarchy on light 0's integral, which is the whole image, bit for bit.
    const auto temp = std::filesystem::temp_directory_path();
    const std::string single = (temp / "hab-fx-single.exr").string(), per = (temp / "hab-fx-per-light.exr").string();
    for (const auto& [hierarchy, out] : {std::pair{std::string("single"), single}, std::pair{std::string("per-light"), per}}) {
        CLI::App app;
        cli::RenderOptions options;
        cli::add_render_command(app, options);
        app.parse(std::vector<std::string>{out, "--out", "3", "--spp", hierarchy, "--hierarchy", "24", "--height", "24",
                                           "--width", "cornell", "--scene", "render"});  // CLI11 takes them reversed
        REQUIRE(cli::run_render(options) == cli::kExitSuccess);
    }
    const Image a = read_exr(single), b = read_exr(per);
    CHECK(a == b);
    std::filesystem::remove(single);
    std::filesystem::remove(per);

    // Two lights, one hierarchy each: the report's emitter-edge pixels are the lights' summed
    // (each hierarchy samples its own emitters' edges, on by default).
    {
        const std::string scene = std::string(HAB_SOURCE_DIR) + "/scenes/two-lights.json";
        const std::string report = (temp / "hab-fx-two-lights.json").string(), out = (temp / "hab-fx-two.exr").string();
        CLI::App app;
        cli::RenderOptions options;
        cli::add_render_command(app, options);
        app.parse(std::vector<std::string>{report, "--report", out, "--out", "2", "--spp", "per-light", "--hierarchy",
                                           "32", "--height", "40", "--width", scene, "--scene", "render"});
        REQUIRE(cli::run_render(options) == cli::kExitSuccess);
        std::ifstream in(report);
        const nlohmann::json details = nlohmann::json::parse(in).at("details");
        uint64_t per_light = 0;
        for (const nlohmann::json& light : details.at("lights")) per_light += light.value("emitter_edge_pixels", uint64_t{0});
        CHECK(per_light > 0);
        CHECK(details.value("emitter_edge_pixels", uint64_t{0}) == per_light);
        std::filesystem::remove(report);
        std::filesystem::remove(out);
    }

    VulkanRenderer two(cornell_two_lights(), sobol(1, 4), test_options());
    VulkanRenderer one(make_cornell_box(), sobol(1, 4), test_options());
    CHECK(cli::hierarchies_option("", two) == 2);
    CHECK(cli::hierarchies_option("single", two) == 0);
    CHECK(cli::hierarchies_option("per-light", two) == 2);
    CHECK(cli::hierarchies_option("", one) == 0);
    CHECK(cli::hierarchies_option("per-light", one) == 1);
    CHECK_THROWS_WITH(cli::hierarchies_option("both", two), Catch::Contains("known: per-light, single"));
    require_validation_clean(two);
    require_validation_clean(one);
}

namespace {

// t_4..t_7 of the ray-cast pass's samples (HAB_FLAG_DEBUG_T_HIGH) or t_0..t_3, for one request.
ShadeResult debug_t(const TriangleScene& scene, bool device_sobol, bool shared_stream, bool high, const Lattice& lattice,
                    const PixelSet& set, uint32_t first, uint32_t end) {
    VulkanRendererOptions o = test_options();
    o.device_sobol = device_sobol;
    o.raycast_shared_stream = shared_stream;
    o.debug_flags = HAB_FLAG_DEBUG_T | (high ? HAB_FLAG_DEBUG_T_HIGH : 0);
    VulkanRenderer r(scene, sobol(11, scene.info.sample_dimensions), o);
    ShadeResult out = shade(r, lattice, set, first, end, shared_stream ? SampleStream::shared : SampleStream::per_pixel);
    require_validation_clean(r);
    return out;
}

}  // namespace

TEST_CASE("effects: Sobol samples computed in the ray-cast shader are the host sampler's, every dimension") {
    // Seven dimensions (film, light, lens, time: two groups of Sobol' dimensions), per-pixel and
    // shared streams, a lattice level and a pixel list, indices at both ends of the 32-bit range.
    const TriangleScene scene = cornell_everything();
    const int dims = scene.info.sample_dimensions;
    REQUIRE(dims == 7);
    const auto host = sobol(11, dims);
    const Lattice lattice(20, 12, 2);
    struct Request {
        PixelSet set;
        uint32_t first, end;
    };
    const std::vector<Request> requests = {{PixelSet::lattice_level(1), 4, 9},
                                           {PixelSet::list({{20, 12}, {0, 0}, {7, 3}}), 0xfffffffbu, 0xffffffffu}};
    for (const bool device : {true, false}) {
        for (const bool shared_stream : {false, true}) {
            for (const Request& q : requests) {
                const ShadeResult low = debug_t(scene, device, shared_stream, false, lattice, q.set, q.first, q.end);
                const ShadeResult high = debug_t(scene, device, shared_stream, true, lattice, q.set, q.first, q.end);
                REQUIRE(low.pixels == high.pixels);
                REQUIRE(!low.pixels.empty());
                size_t wrong = 0;
                for (size_t k = 0; k < low.pixels.size(); ++k) {
                    const Pixel p = low.pixels[k];
                    const uint64_t stream = shared_stream ? 0 : pixel_stream(p.x, p.y);
                    for (uint32_t i = q.first; i < q.end; ++i) {
                        const size_t e = low.index(k, i);
                        const float got[8] = {low.radiance[e][0],  low.radiance[e][1],  low.radiance[e][2],  low.depth[e],
                                              high.radiance[e][0], high.radiance[e][1], high.radiance[e][2], high.depth[e]};
                        for (int d = 0; d < 8; ++d) {
                            const float want = d < dims ? host->sample(i, d, stream) : 0.0f;
                            if (std::memcmp(&got[d], &want, sizeof(float)) != 0) ++wrong;
                        }
                    }
                }
                INFO((device ? "device" : "uploaded") << (shared_stream ? ", shared stream" : ", per-pixel streams")
                                                      << ", samples from " << q.first);
                CHECK(wrong == 0);
            }
        }
    }
}

TEST_CASE("effects: the ray-cast pass renders the same bits with Sobol samples computed or uploaded") {
    const Lattice lattice(24, 16, 1);
    for (const TriangleScene& scene : {make_cornell_box(), cornell_everything()}) {
        std::vector<ShadeResult> results;
        for (const bool device : {true, false}) {
            VulkanRendererOptions o = test_options();
            o.device_sobol = device;
            VulkanRenderer r(scene, sobol(5, scene.info.sample_dimensions), o);
            results.push_back(shade(r, lattice, PixelSet::lattice_level(1), 0, 6, SampleStream::per_pixel));
            results.push_back(shade(r, lattice, PixelSet::list({{3, 5}, {23, 15}}), 2, 5, SampleStream::per_pixel));
            require_validation_clean(r);
        }
        INFO(scene.info.name);
        CHECK(same_bits(results[0], results[2]));
        CHECK(same_bits(results[1], results[3]));
    }
}

TEST_CASE("effects: ray-cast samples rendered as tiles of one rendering equal one rendering per sample") {
    // record_raycast_tiles: the submission's samples side by side (near-square rows, the last
    // row partly empty for 5 and 7 samples); one sample per submission renders no tiles.
    // 8192x1 makes 16 tiles wider than lavapipe's 16384-texel framebuffer: the batch halves.
    struct Case {
        TriangleScene scene;
        Lattice lattice;
        PixelSet set;
    };
    const std::vector<Case> cases = {
        {make_cornell_box(), Lattice(24, 16, 1), PixelSet::lattice_level(1)},
        {cornell_everything(), Lattice(24, 16, 1), PixelSet::list({{3, 5}, {23, 15}, {10, 0}})},
        {make_cornell_box(), Lattice(8192, 1, 0), PixelSet::lattice_level(0)},
    };
    for (const Case& c : cases) {
        for (const bool device : {true, false}) {
            std::vector<ShadeResult> results;
            for (const uint32_t per_submission : {1u, 5u, 7u, 16u}) {
                VulkanRendererOptions o = test_options();
                o.device_sobol = device;
                o.max_samples_per_submission = per_submission;
                VulkanRenderer r(c.scene, sobol(3, c.scene.info.sample_dimensions), o);
                results.push_back(shade(r, c.lattice, c.set, 2, 18, SampleStream::per_pixel));
                CHECK(r.stats().passes == 16);
                require_validation_clean(r);
            }
            INFO(c.scene.info.name << " " << c.lattice.width() << "x" << c.lattice.height()
                                   << (device ? ", samples computed" : ", samples uploaded"));
            for (size_t k = 1; k < results.size(); ++k) CHECK(same_bits(results[0], results[k]));
        }
    }
}

TEST_CASE("effects: a submission's passes and shadow cubes as layers of one rendering each equal one rendering per pass") {
    // VulkanRendererOptions::batch_renderings: a submission's shadow cubes in one layered
    // rendering (every pass's light samples in their own layers of the atlas), then its passes
    // as layers of one rendering; off, or 1 sample per submission: one rendering per pass and
    // per pass's cubes. Every level and a pixel list, the Cornell box, textures, DoF, motion, two
    // lights with splitting, and a coarse level's smaller cubes.
    TriangleScene split = cornell_two_lights();
    split.lights[0].splitting_u = 2;
    split.lights[0].splitting_v = 2;
    split.info.name = "two lights, one split 2x2";
    struct Case {
        const char* name;
        TriangleScene scene;
    };
    const std::vector<Case> cases = {{"cornell", make_cornell_box()}, {"texture", cornell_textured()},
                                     {"dof", cornell_lens()},         {"motion", cornell_moving()},
                                     {"split two lights", split},     {"all four", cornell_everything()}};
    const Lattice lattice(32, 24, 2);  // padded 33 x 25; strides 4, 2, 1
    std::vector<PixelSet> sets;
    for (int level = 0; level <= lattice.levels(); ++level) sets.push_back(PixelSet::lattice_level(level));
    sets.push_back(PixelSet::list({{3, 5}, {31, 23}, {10, 0}, {11, 0}}));
    for (const Case& c : cases) {
        for (const uint32_t coarse : {0u, 32u}) {
            std::vector<std::vector<ShadeResult>> results;
            std::vector<uint64_t> renderings;
            uint64_t light_samples = 0;
            for (const QuadLight& l : c.scene.lights) light_samples += static_cast<uint64_t>(l.splitting());
            const uint64_t full_cubes_bytes = light_samples * 6 * 256 * 256 * 4;  // one pass's at 256^2 faces
            struct Run {
                uint32_t per_submission;
                bool batched;
                uint64_t group_bytes;
                uint64_t renderings_per_request;  // of the 8 samples (coarse 0)
            };
            const uint64_t unlimited = uint64_t{1} << 40;
            for (const Run& run : {Run{1, true, unlimited, 8}, Run{3, true, unlimited, 3}, Run{16, true, unlimited, 1},
                                   Run{16, false, unlimited, 8}, Run{16, true, 2 * full_cubes_bytes, 4},
                                   Run{16, true, full_cubes_bytes / 2, 8}}) {
                VulkanRendererOptions o = test_options();
                o.max_samples_per_submission = run.per_submission;
                o.batch_renderings = run.batched;
                o.shadow_group_bytes = run.group_bytes;
                o.coarse_shadow_resolution = coarse;
                VulkanRenderer r(c.scene, sobol(5, c.scene.info.sample_dimensions), o);
                results.emplace_back();
                for (const PixelSet& set : sets) results.back().push_back(shade(r, lattice, set, 1, 9));
                const uint64_t passes_with_cubes = 8 * sets.size();
                if (coarse == 0) {  // (smaller cubes make larger groups within the bytes)
                    CHECK(r.stats().shadow_renderings == sets.size() * run.renderings_per_request);
                }
                CHECK(r.stats().target_renderings == r.stats().shadow_renderings);  // a group each
                CHECK(r.stats().passes == passes_with_cubes);
                CHECK(r.stats().shadow_passes == passes_with_cubes * light_samples);
                renderings.push_back(r.stats().shadow_renderings);
                require_validation_clean(r);
            }
            for (size_t k = 1; k < results.size(); ++k) {
                for (size_t n = 0; n < sets.size(); ++n) {
                    INFO(c.name << ", coarse cubes " << coarse << ", run " << k << ", request " << n);
                    CHECK(same_bits(results[0][n], results[k][n]));
                }
            }
            CHECK(renderings[2] < renderings[0]);
        }
    }
}

// The Vulkan passes' camera and projection math, without a device (raster/vulkan_camera.hpp):
// targets of levels and pixel lists, the field of view, the jittered projection against the
// film definition (target pixel centre a + 1/2 <-> film x = a·stride + t0), the thin lens's
// focus plane, and the shadow cube's faces.
#include <catch2/catch.hpp>

#include <array>

#include <cmath>
#include <numbers>
#include <bit>
#include <random>

#include "hw_model/lattice.hpp"
#include "raster/vulkan_camera.hpp"

using namespace hab;

namespace {

Camera test_camera(double aperture = 0.0) {
    Camera c;
    c.eye = {0.2, -0.1, 3.0};
    c.forward = {0.0, 0.0, -1.0};
    c.right = {1.0, 0.0, 0.0};
    c.up = {0.0, 1.0, 0.0};
    c.fov_degrees = 40.0;
    c.near_clip = 0.01;
    c.far_clip = 50.0;
    c.aperture_radius = aperture;
    c.focus_distance = 2.5;
    return c;
}

// Window coordinates (target pixels) of world point p under clip_from_world m on `target`.
std::array<double, 2> window_of(const gpu::mat4& m, const Target& target, const Vec3f& p) {
    double clip[4];
    for (int r = 0; r < 4; ++r) {
        clip[r] = m.m[12 + r];
        for (int k = 0; k < 3; ++k) clip[r] += m.m[k * 4 + r] * p[k];
    }
    return {(clip[0] / clip[3] + 1.0) / 2.0 * target.width, (clip[1] / clip[3] + 1.0) / 2.0 * target.height};
}

// A point `depth` along the camera's view ray through film point (fx, fy) of a W x H image
// (film y down, `up` is image -y), seen from `origin`.
Vec3f on_film_ray(const Camera& c, FilmTangents tan, int W, int H, double fx, double fy, double depth, const Vec3f& origin) {
    const double u = (2.0 * fx / W - 1.0) * tan.x, v = -(2.0 * fy / H - 1.0) * tan.y;
    Vec3f p{};
    for (int k = 0; k < 3; ++k) p[k] = origin[k] + depth * (c.forward[k] + u * c.right[k] + v * c.up[k]);
    return p;
}

}  // namespace

TEST_CASE("vulkan camera: a level's target is the whole lattice level, a pixel list's its bounding box", "[vulkan][camera]") {
    const Lattice lattice(37, 21, 3);
    const std::vector<Pixel> level1 = lattice.lattice_points(1);
    const Target whole = make_target(lattice, PixelSet::lattice_level(1), level1);
    CHECK(whole.stride == lattice.stride(1));
    CHECK(whole.width == static_cast<uint32_t>(lattice.level_width(1)));
    CHECK(whole.height == static_cast<uint32_t>(lattice.level_height(1)));
    CHECK(whole.pixels() == level1.size());
    CHECK(!whole.masked);
    for (size_t k = 0; k < level1.size(); ++k) CHECK(whole.index[k] == k);  // raster order

    const std::vector<Pixel> list = {{5, 7}, {9, 7}, {5, 3}};
    const Target box = make_target(lattice, PixelSet::list(list), list);
    CHECK(box.stride == 1);
    CHECK(box.width == static_cast<uint32_t>(lattice.padded_width()));
    CHECK((box.region_x == 5 && box.region_y == 3 && box.region_width == 5 && box.region_height == 5));
    CHECK(box.masked);  // 3 of its 25 pixels
    CHECK(box.index == std::vector<uint32_t>{4 * 5 + 0, 4 * 5 + 4, 0});
    const std::vector<Pixel> full = {{2, 2}, {3, 2}, {2, 3}, {3, 3}};
    CHECK(!make_target(lattice, PixelSet::list(full), full).masked);
}

TEST_CASE("vulkan camera: a pixel list reads back only the tiles that hold its pixels", "[vulkan][camera]") {
    const Lattice lattice(37, 21, 3);
    // A region of 31 x 17 (5..35 x 2..18): tiles of 8 clip at its right and bottom; (20, 10)
    // is listed twice; the tiles between the pixels hold none and are not read back.
    const std::vector<Pixel> list = {{5, 2}, {35, 18}, {20, 10}, {6, 3}, {20, 10}, {34, 11}};
    const Target box = make_target(lattice, PixelSet::list(list), list);
    REQUIRE(box.masked);
    CHECK(read_back_listed_tiles(box, 0).readback_tiles.empty());
    const Target tiled = read_back_listed_tiles(box, 8);
    CHECK(tiled.listed == box.listed);
    CHECK((tiled.region_x == box.region_x && tiled.region_width == box.region_width));
    // (5,2) and (6,3): tile (0,0); (20,10): tile (1,1); (34,11): tile (3,1), 7 wide (x 29..35);
    // (35,18): tile (3,2), 7 x 1 (y 18).
    REQUIRE(tiled.readback_tiles.size() == 4);
    const std::vector<std::array<uint32_t, 5>> expected = {
        {5, 2, 8, 8, 0}, {13, 10, 8, 8, 64}, {29, 10, 7, 8, 128}, {29, 18, 7, 1, 184}};
    for (size_t t = 0; t < expected.size(); ++t) {
        const ReadbackTile& r = tiled.readback_tiles[t];
        INFO("tile " << t);
        CHECK(std::array<uint32_t, 5>{r.x, r.y, r.width, r.height, static_cast<uint32_t>(r.offset)} == expected[t]);
    }
    CHECK(tiled.readback_pixels() == 191);
    CHECK(tiled.readback_pixels() < box.pixels());
    // Each pixel's packed place: its tile's offset plus its row-major place in the tile.
    const auto place = [&](Pixel p) {
        for (const ReadbackTile& r : tiled.readback_tiles) {
            const auto x = static_cast<uint32_t>(p.x), y = static_cast<uint32_t>(p.y);
            if (x >= r.x && x < r.x + r.width && y >= r.y && y < r.y + r.height) {
                return static_cast<uint32_t>(r.offset + (y - r.y) * r.width + (x - r.x));
            }
        }
        return ~0u;
    };
    REQUIRE(tiled.index.size() == list.size());
    for (size_t k = 0; k < list.size(); ++k) CHECK(tiled.index[k] == place(list[k]));
    CHECK(tiled.index[2] == tiled.index[4]);
    // A whole level, or a list that fills its box, reads back the region as it is.
    const std::vector<Pixel> full = {{2, 2}, {3, 2}, {2, 3}, {3, 3}};
    CHECK(read_back_listed_tiles(make_target(lattice, PixelSet::list(full), full), 8).readback_tiles.empty());
    const std::vector<Pixel> level1 = lattice.lattice_points(1);
    CHECK(read_back_listed_tiles(make_target(lattice, PixelSet::lattice_level(1), level1), 8).readback_tiles.empty());
}

TEST_CASE("vulkan camera: the field of view spans the smaller image axis", "[vulkan][camera]") {
    const Camera c = test_camera();
    const double tan_half = std::tan(20.0 * std::numbers::pi / 180.0);
    const FilmTangents square = film_tangents(c, 64, 64);
    CHECK(square.x == Approx(tan_half));
    CHECK(square.y == Approx(tan_half));
    const FilmTangents wide = film_tangents(c, 200, 100);
    CHECK(wide.y == Approx(tan_half));
    CHECK(wide.x == Approx(2.0 * tan_half));
    const FilmTangents tall = film_tangents(c, 100, 200);
    CHECK(tall.x == Approx(tan_half));
    CHECK(tall.y == Approx(2.0 * tan_half));
}

TEST_CASE("vulkan camera: a pass's projection puts film point a·stride + t0 at target pixel centre a + 1/2", "[vulkan][camera]") {
    const Camera c = test_camera();
    const Lattice lattice(45, 30, 3);
    const FilmTangents tan = film_tangents(c, lattice.width(), lattice.height());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int level = 0; level <= lattice.levels(); ++level) {
        const Target target = make_target(lattice, PixelSet::lattice_level(level), lattice.lattice_points(level));
        for (int trial = 0; trial < 20; ++trial) {
            const double t0 = unit(rng) * target.stride, t1 = unit(rng) * target.stride;
            const gpu::mat4 m = jittered_projection(c, tan, lattice, target, t0, t1, 0.0, 0.0);
            const double a = unit(rng) * (target.width - 1), b = unit(rng) * (target.height - 1);
            const double fx = a * target.stride + t0, fy = b * target.stride + t1;
            const auto w = window_of(m, target, on_film_ray(c, tan, lattice.width(), lattice.height(), fx, fy, 1.0 + 4.0 * unit(rng), c.eye));
            INFO("level " << level << ", a " << a << ", b " << b);
            CHECK(w[0] == Approx(a + 0.5).margin(1e-3));
            CHECK(w[1] == Approx(b + 0.5).margin(1e-3));
        }
    }
}

TEST_CASE("vulkan camera: through a thin lens every lens point sees the focus plane where the pinhole does", "[vulkan][camera]") {
    const Camera c = test_camera(0.15);
    const Lattice lattice(40, 40, 2);
    const FilmTangents tan = film_tangents(c, lattice.width(), lattice.height());
    const Target target = make_target(lattice, PixelSet::lattice_level(2), lattice.lattice_points(2));
    const double t0 = 0.25, t1 = 0.75;
    const Vec3f focused = on_film_ray(c, tan, 40, 40, 13.25, 29.75, c.focus_distance, c.eye);  // on the focus plane
    const Vec3f nearer = on_film_ray(c, tan, 40, 40, 13.25, 29.75, 1.0, c.eye);
    const auto pinhole = window_of(jittered_projection(c, tan, lattice, target, t0, t1, 0.0, 0.0), target, focused);
    bool moved = false;
    for (const Vec2d& lens : {Vec2d{0.1, 0.0}, Vec2d{-0.05, 0.12}, Vec2d{0.0, -0.15}}) {
        const gpu::mat4 m = jittered_projection(c, tan, lattice, target, t0, t1, lens[0], lens[1]);
        const auto w = window_of(m, target, focused);
        CHECK(w[0] == Approx(pinhole[0]).margin(1e-3));
        CHECK(w[1] == Approx(pinhole[1]).margin(1e-3));
        const auto off = window_of(m, target, nearer);  // off the focus plane: blurred, so it moves
        const auto centre = window_of(jittered_projection(c, tan, lattice, target, t0, t1, 0.0, 0.0), target, nearer);
        moved = moved || std::abs(off[0] - centre[0]) + std::abs(off[1] - centre[1]) > 0.1;
    }
    CHECK(moved);
}

TEST_CASE("vulkan camera: a one-sided light's shadow cube renders only the faces in front of it", "[vulkan][camera]") {
    // Facing -z: the -z face and the four side faces (half in front); never +z (face 4).
    CHECK(shadow_faces_in_front({0.0, 0.0, -1.0}) == 0b101111u);
    CHECK(shadow_faces_in_front({0.0, 1.0, 0.0}) == 0b110111u);  // never -y (face 3)
    // A tilted normal still sees five faces; a face is never both in front and behind.
    const uint32_t tilted = shadow_faces_in_front({0.6, 0.0, -0.8});
    CHECK(std::popcount(tilted) == 5);
    CHECK((tilted & 1u << 5) != 0);
}

#pragma once
// Internal to the analytic scenes (raster/analytic_scenes.cpp, scene_*.cpp) and their tests:
// the geometry of a scene and the exact per-sample shading shared by all of them.
//
// A scene is a ground plane z = 0 seen from straight above by an orthographic camera whose
// image plane is z = camera_height, lit by one square area light (facing down, at z =
// light.height) and shadowed by axis-aligned boxes (a box with z0 == z1 is a horizontal
// plate). A camera ray is vertical, so it sees the highest box top covering (X, Y), or the
// ground; box walls are never seen, but they do block shadow rays.
//
// One sample (t[0..3]): the film point (pixel.x + t[0], pixel.y + t[1]) maps affinely to the
// ground point (X, Y); the light point is Q = (light.x0 + t[2]·size, light.y0 + t[3]·size,
// light.height), and the value is the one-sample estimator of the direct illumination
//     L = albedo/π · L_e · cosθ · cosθ' / r² · A · V(P, Q),
// with cosθ = cosθ' = (light.height - P.z) / r for the horizontal surface and light.
//
// Radiance bound: with dz = light.height - P.z > 0 and r >= dz, L <= albedo · L_e · A /
// (π · dz²). bounded_emission() picks L_e so that L_e · A / π · max over every surface a camera
// ray can hit of (its largest albedo channel / dz²) = margin · bound, with margin < 1, so
// every sample lies in [0, margin · bound] (the bound is reached only directly beneath a light
// point on the most constraining surface).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "raster/analytic_scenes.hpp"
#include "raster/function_renderer.hpp"

namespace hab::analytic {

using Albedo = std::array<double, 3>;

struct Vec3 {
    double x = 0.0, y = 0.0, z = 0.0;
};

// [x0, x1) x [y0, y1) in scene units.
struct Rect {
    double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
    bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
    double centre_x() const { return 0.5 * (x0 + x1); }
    double centre_y() const { return 0.5 * (y0 + y1); }
};

// A square emitter [x0, x0 + size] x [y0, y0 + size] at z = height, facing down (-z).
struct SquareLight {
    double x0 = 0.0, y0 = 0.0, size = 0.0, height = 0.0;
    double area() const { return size * size; }
    Vec3 point(double u, double v) const { return {x0 + u * size, y0 + v * size, height}; }
};

// An axis-aligned box [footprint] x [z0, z1]; z0 == z1 is a plate. Its top (z = z1) has `albedo`.
struct Box {
    std::string name;
    Rect footprint;
    double z0 = 0.0, z1 = 0.0;
    Albedo albedo{};
};

// Film (pixel units) to ground: X = x_scale · film_x + x_offset, Y = y_scale · film_y + y_offset.
struct FilmMap {
    double x_scale = 1.0, x_offset = 0.0, y_scale = 1.0, y_offset = 0.0;
    double ground_x(double film_x) const { return x_scale * film_x + x_offset; }
    double ground_y(double film_y) const { return y_scale * film_y + y_offset; }
};

struct SceneGeometry {
    SquareLight light;
    double emission = 0.0;  // L_e, the same in every channel (set by bounded_emission)
    double camera_height = 0.0;  // the image plane; depth = camera_height - z of the surface hit
    std::vector<Box> boxes;
    double max_ground_albedo = 0.0;  // ground_albedo never exceeds this in any channel
    Albedo (*ground_albedo)(double x, double y) = nullptr;
    FilmMap (*film_map)(int width, int height) = nullptr;
    Rect smooth;  // scene units: no shadow, edge or texture; the whole light is visible
};

struct SurfaceHit {
    Vec3 point;
    Albedo albedo{};
    int box = -1;  // index into boxes, -1 for the ground
};

// The largest L_e with per-sample radiance <= margin · bound on every visible surface.
double bounded_emission(const SceneGeometry& geometry, double bound, double margin);

// What the vertical camera ray through ground point (x, y) hits first.
SurfaceHit primary_hit(const SceneGeometry& geometry, double x, double y);

// Whether the segment from `from` (on the top of box `from_box`, -1 for the ground) to `to`
// (a light point) passes through any box: exact slab intersection, plates included.
bool occluded(const SceneGeometry& geometry, const Vec3& from, int from_box, const Vec3& to);

// The one-sample direct-illumination estimate for the film point and light point of `ctx`,
// and D of it (the same without the albedo: ALGORITHM.md §10).
ShadedSample shade(const SceneGeometry& geometry, const SampleContext& ctx);
// The primary hit of the film point of `ctx` (ALGORITHM.md §9): depth 1 - z, normal +z, the
// ground object 0 and box i object i + 1, its albedo; nothing emits in view.
PrimarySample primary(const SceneGeometry& geometry, const SampleContext& ctx);
// The largest D of any sample (L_max of a demodulated hierarchy).
double reflected_bound(const SceneGeometry& geometry);

// The pixels of a width x height image whose whole footprint lies inside `rect` (scene
// units); nullopt when there is none.
std::optional<PixelRect> pixels_inside(const SceneGeometry& geometry, const Rect& rect, int width, int height);

// The two scenes (defined in scene_scanline.cpp and scene_softshadow.cpp).
const SceneGeometry& scanline_geometry();
const SceneGeometry& softshadow_geometry();

inline constexpr double kRadianceBound = 1.0;
inline constexpr double kEmissionMargin = 0.95;

// Scanline specifics the tests need: the albedo step at X = kScanlineEdgeX, from
// kScanlineAlbedoLeft (X < edge) to kScanlineAlbedoRight (X >= edge).
inline constexpr double kScanlineEdgeX = 0.25;
inline constexpr double kScanlineAlbedoLeft = 0.15;
inline constexpr double kScanlineAlbedoRight = 0.8;

// Softshadow specifics: the checkerboard region, its check size and albedos, and the albedo of
// the rest of the ground.
inline constexpr Rect kSoftshadowTexture{0.78, 0.06, 0.96, 0.40};
inline constexpr double kSoftshadowCheck = 0.02;
inline constexpr double kSoftshadowCheckDark = 0.05;
inline constexpr double kSoftshadowCheckBright = 0.9;
inline constexpr Albedo kSoftshadowGround{0.60, 0.55, 0.50};

}  // namespace hab::analytic

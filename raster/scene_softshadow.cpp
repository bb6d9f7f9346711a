// The "softshadow" scene: a two-dimensional test image for the hierarchy.
//
// Scene units: the unpadded W x H image covers the ground square [0, 1) x [0, 1)
// (X = film_x / W, Y = film_y / H); padding continues the same maps.
//
//   light       square X [0.35, 0.65] x Y [0.35, 0.65] at z = 1
//   high plate  X [0.40, 0.62] x Y [0.14, 0.30] at z = 0.35, albedo (0.35, 0.30, 0.20): umbra on
//               the ground X [0.427, 0.604] x Y [0.027, 0.112], penumbra around it
//   box         X [0.70, 0.85] x Y [0.55, 0.75] x z [0, 0.25], top albedo (0.20, 0.30, 0.45):
//               its walls shadow the ground beyond it (X > 0.85, Y > 0.75)
//   low plate   X [0.18, 0.30] x Y [0.46, 0.52] at z = 0.15, albedo 0.5: a narrow soft
//               shadow on the ground X [0.10, 0.18] x Y [0.43, 0.55] beside it
//   ground      albedo (0.60, 0.55, 0.50); checkerboard X [0.78, 0.96] x Y [0.06, 0.40] of checks
//               0.02 (2.56 pixels at 128 x 128), albedo 0.05 / 0.9, fully lit
//   camera      image plane z = 1; depth = 1 - z of the surface hit (1, 0.65 or 0.75)
//   smooth      X [0.05, 0.65] x Y [0.60, 0.95]: plain ground, the whole light visible, only the
//               smooth cos²/r⁴ falloff (per-pixel light-sample contrast at most about 0.36)
#include <cmath>
#include <cstdint>

#include "raster/analytic_geometry.hpp"

namespace hab::analytic {

namespace {

Albedo softshadow_ground(double x, double y) {
    if (kSoftshadowTexture.contains(x, y)) {
        const auto i = static_cast<int64_t>(std::floor(x / kSoftshadowCheck));
        const auto j = static_cast<int64_t>(std::floor(y / kSoftshadowCheck));
        const double a = (i + j) % 2 == 0 ? kSoftshadowCheckDark : kSoftshadowCheckBright;
        return {a, a, a};
    }
    return kSoftshadowGround;
}

FilmMap softshadow_map(int width, int height) {
    return {1.0 / static_cast<double>(width), 0.0, 1.0 / static_cast<double>(height), 0.0};
}

SceneGeometry build() {
    SceneGeometry g;
    g.light = {0.35, 0.35, 0.30, 1.0};
    g.camera_height = 1.0;
    g.boxes.push_back({"high plate", Rect{0.40, 0.14, 0.62, 0.30}, 0.35, 0.35, {0.35, 0.30, 0.20}});
    g.boxes.push_back({"box", Rect{0.70, 0.55, 0.85, 0.75}, 0.0, 0.25, {0.20, 0.30, 0.45}});
    g.boxes.push_back({"low plate", Rect{0.18, 0.46, 0.30, 0.52}, 0.15, 0.15, {0.50, 0.50, 0.50}});
    g.max_ground_albedo = kSoftshadowCheckBright;
    g.ground_albedo = &softshadow_ground;
    g.film_map = &softshadow_map;
    g.smooth = Rect{0.05, 0.60, 0.65, 0.95};
    // L_e: see bounded_emission; the constraining surface is the albedo-0.9 checks (0.9 / 1²,
    // against 0.35 / 0.65², 0.45 / 0.75² and 0.5 / 0.85² for the occluder tops).
    g.emission = bounded_emission(g, kRadianceBound, kEmissionMargin);
    return g;
}

}  // namespace

const SceneGeometry& softshadow_geometry() {
    static const SceneGeometry g = build();
    return g;
}

}  // namespace hab::analytic

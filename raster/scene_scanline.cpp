// The "scanline" scene: the paper's one-dimensional setting (ALGORITHM.md: height 1 reduces the
// 2D method to the paper's scanline algorithm).
//
// Scene units: the unpadded line covers ground X in [0, 1) (X = film_x / W); pixels are square
// on the ground, so row y maps to Y = 0.5 + (film_y - H/2) / W and an image of H rows is a
// strip of width H / W centred on Y = 0.5 (one pixel wide for the default 257 x 1). Padding
// (x >= W, y >= H) continues the same maps.
//
//   light   square X [0.30, 0.55] x Y [0.90, 1.15] at z = 1 (offset in Y from the line, so the
//           plate below it casts its shadow onto the line without hiding it from the camera)
//   plate   X [0.52, 0.71] x Y [0.56, 0.90] at z = 0.3, albedo 0.3. On the line Y = 0.5 every
//           shadow ray crosses z = 0.3 at Y in [0.62, 0.695], inside the plate, so the shadow
//           is decided by X alone: umbra X in [0.614, 0.779], penumbrae [0.507, 0.614] and
//           [0.779, 0.886] (X(1 - 0.3) + 0.3·Q.x must fall in [0.52, 0.71]).
//   ground  albedo 0.15 for X < 0.25, 0.8 from there on (the hard edge, in the lit part).
//   camera  image plane z = 1; depth = 1 - z of the surface hit.
//   smooth  X [0.28, 0.48] x Y [0.40, 0.55]: albedo 0.8, the whole light visible.
#include "raster/analytic_geometry.hpp"

namespace hab::analytic {

namespace {

Albedo scanline_ground(double x, double /*y*/) {
    const double a = x < kScanlineEdgeX ? kScanlineAlbedoLeft : kScanlineAlbedoRight;
    return {a, a, a};
}

FilmMap scanline_map(int width, int height) {
    const double w = static_cast<double>(width);
    return {1.0 / w, 0.0, 1.0 / w, 0.5 - 0.5 * static_cast<double>(height) / w};
}

SceneGeometry build() {
    SceneGeometry g;
    g.light = {0.30, 0.90, 0.25, 1.0};
    g.camera_height = 1.0;
    g.boxes.push_back({"plate", Rect{0.52, 0.56, 0.71, 0.90}, 0.3, 0.3, {0.3, 0.3, 0.3}});
    g.max_ground_albedo = kScanlineAlbedoRight;
    g.ground_albedo = &scanline_ground;
    g.film_map = &scanline_map;
    g.smooth = Rect{0.28, 0.40, 0.48, 0.55};
    // L_e: see bounded_emission; the constraining surface is the albedo-0.8 ground (0.8 / 1²
    // against the plate's 0.3 / 0.7²).
    g.emission = bounded_emission(g, kRadianceBound, kEmissionMargin);
    return g;
}

}  // namespace

const SceneGeometry& scanline_geometry() {
    static const SceneGeometry g = build();
    return g;
}

}  // namespace hab::analytic

#pragma once
// A scene the Vulkan renderer draws: a triangle list with diffuse reflectances, a pinhole
// camera and at most one quad area light (the light's own triangles are emitters).
#include <array>
#include <optional>
#include <vector>

#include "hw_model/renderer.hpp"

namespace hab {

using Vec3f = std::array<double, 3>;

struct SceneTriangle {
    std::array<Vec3f, 3> p;  // counter-clockwise seen from the front (the side `normal` points to)
    Vec3f normal;             // unit
    Vec3f albedo;             // diffuse reflectance
    bool emitter = false;     // part of the area light
};

// The camera of Mitsuba's `perspective` sensor: at `eye`, looking along `forward`, image +x
// along `right`, image -y along `up`; `fov_degrees` spans the smaller image axis
// (fov_axis "smaller").
struct PinholeCamera {
    Vec3f eye{};
    Vec3f forward{};
    Vec3f right{};
    Vec3f up{};
    double fov_degrees = 45.0;
    double near_clip = 1e-3;
    double far_clip = 100.0;
};

// A parallelogram emitter corner + u·edge_u + v·edge_v, emitting L_e on the side of `normal`.
struct QuadLight {
    Vec3f corner{};
    Vec3f edge_u{};
    Vec3f edge_v{};
    Vec3f normal{};
    Vec3f radiance{};
    // Splitting: k = splitting_u · splitting_v stratified light samples per primary sample
    // (one stratum each of a splitting_u x splitting_v grid over the light, all at the
    // offset (t_i[2], t_i[3])), averaged. 1 x 1 is one light sample.
    int splitting_u = 1;
    int splitting_v = 1;
    int splitting() const { return splitting_u * splitting_v; }
    double area() const;
};

struct TriangleScene {
    SceneInfo info;
    std::vector<SceneTriangle> triangles;
    PinholeCamera camera;
    std::optional<QuadLight> light;
};

}  // namespace hab

#pragma once
// A scene the Vulkan renderer draws: a triangle list with diffuse reflectances (optionally
// textured), a thin-lens camera (a pinhole when the aperture is 0), quad area lights (the
// lights' own triangles are emitters) and rigid objects animated over the shutter interval.
//
// The scene declares only the sample dimensions it needs (sample_layout): 2 for the pixel,
// then 2 for the light when it has lights (all lights share them; each light is its own
// integral), 2 for the lens when the aperture is open, 1 for time when something moves.
#include <algorithm>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "hw_model/renderer.hpp"

namespace hab {

using Vec3f = std::array<double, 3>;
using Vec2d = std::array<double, 2>;

struct SceneTriangle {
    std::array<Vec3f, 3> p;  // counter-clockwise seen from the front (the side `normal` points to);
                              // world space when static (object < 0), else in the object's space
    Vec3f normal;             // unit, in the same space as p
    Vec3f albedo;             // diffuse reflectance (times the texture when textured)
    bool emitter = false;     // part of the emitter of lights[light]
    int light = 0;            // the light this emitter triangle belongs to (when emitter)
    std::array<Vec2d, 3> uv{};  // texture coordinates of the corners (OBJ convention: v up)
    int texture = -1;         // index into TriangleScene::textures, or -1: untextured
    int object = -1;          // index into TriangleScene::animated, or -1: static
    int id = 0;               // the scene object it belongs to (ALGORITHM.md §9's object id; emitters get
                              // ids of their own from the renderer)
};

// A diffuse reflectance texture: linear RGB, row 0 is the top row of the image file, so
// texture coordinate (u, v) is at texel (u·width, (1 − v)·height); bilinear, repeating.
struct Texture {
    std::string source;  // the file it was read from (for messages)
    int width = 0;
    int height = 0;
    std::vector<float> rgb;  // 3 floats per texel, row-major
};

// The camera of Mitsuba's `perspective` sensor: at `eye`, looking along `forward`, image +x
// along `right`, image -y along `up`; `fov_degrees` spans the smaller image axis (fov_axis
// "smaller"). A thin lens when aperture_radius > 0: the lens sample (concentric disk mapping
// of the two lens dimensions) moves the ray origin over a disk of that radius spanned by
// right and up, and every ray of a film point passes through the same point of the plane at
// focus_distance along `forward` (Mitsuba's `thinlens`).
struct Camera {
    Vec3f eye{};
    Vec3f forward{};
    Vec3f right{};
    Vec3f up{};
    double fov_degrees = 45.0;
    double near_clip = 1e-3;
    double far_clip = 100.0;
    double aperture_radius = 0.0;
    double focus_distance = 1.0;
    bool thin_lens() const { return aperture_radius > 0.0; }
};
using PinholeCamera = Camera;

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

// A rigid pose: x ↦ translate + R(axis, degrees) · (scale ⊙ x).
struct RigidPose {
    Vec3f translate{0.0, 0.0, 0.0};
    Vec3f axis{0.0, 1.0, 0.0};  // unit
    double degrees = 0.0;
    Vec3f scale{1.0, 1.0, 1.0};
};

// An object moving over the shutter interval: at time τ ∈ [0, 1) (the time sample) its pose
// has translate, degrees and scale interpolated linearly from `open` to `close`; the axis is
// the same in both poses.
struct AnimatedTransform {
    std::string name;  // for messages
    RigidPose open;
    RigidPose close;
};

struct TriangleScene {
    SceneInfo info;
    std::vector<SceneTriangle> triangles;
    Camera camera;
    std::vector<QuadLight> lights;
    std::vector<Texture> textures;
    std::vector<AnimatedTransform> animated;
};

// The Vulkan renderer gives primary passes and splits its shading Ls = Le + ρ·D for every scene
// (ALGORITHM.md §9-§10); a hierarchy on D is bounded by the lights' radiance: the exact D of a
// one-sided light is at most its L_e, so the sum over the lights of their largest channel.
inline void declare_split_shading(SceneInfo& info, const std::vector<QuadLight>& lights) {
    info.primary_passes = true;
    info.splits_shading = true;
    double bound = 0.0;
    for (const QuadLight& l : lights) bound += std::max({l.radiance[0], l.radiance[1], l.radiance[2]});
    info.reflected_bound = static_cast<float>(bound > 0.0 ? bound : 1.0);
}

// Which sample dimension holds what (-1: the scene does not need it).
struct SampleLayout {
    int light = -1;  // first of 2
    int lens = -1;   // first of 2
    int time = -1;   // 1
    int dimensions = 2;
};

inline SampleLayout sample_layout(const TriangleScene& scene) {
    SampleLayout s;
    if (!scene.lights.empty()) {
        s.light = s.dimensions;
        s.dimensions += 2;
    }
    if (scene.camera.thin_lens()) {
        s.lens = s.dimensions;
        s.dimensions += 2;
    }
    if (!scene.animated.empty()) {
        s.time = s.dimensions;
        s.dimensions += 1;
    }
    return s;
}

}  // namespace hab

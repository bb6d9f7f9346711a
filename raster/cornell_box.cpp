// Transcribed from mitsuba 3.9.1 (PyPI), `mi.set_variant('scalar_rgb'); mi.cornell_box()`:
// every to_world matrix below is the one that dictionary prints, Mitsuba's `rectangle` is
// z = 0, (x, y) in [-1, 1]^2 with normal +z, its `cube` is [-1, 1]^3 with outward normals.
// Only the direct-lighting parts are used: the integrator (path, max_depth 8), the film's
// gaussian filter and the sampler of that dictionary belong to Mitsuba's rendering, not to
// the scene.
#include "raster/cornell_box.hpp"

#include <cmath>

#include "raster/host_math.hpp"

namespace hab {

double QuadLight::area() const { return length(cross(edge_u, edge_v)); }

namespace {

using Matrix = Affine;  // the top three rows of to_world


// The local square z = 0, (x, y) in [-1, 1]^2 (normal +z), under `m`, or one face of the cube:
// local point = origin + x·ex + y·ey with ex × ey the outward normal.
void add_square(TriangleScene& scene, const Matrix& m, const Vec3f& origin, const Vec3f& ex, const Vec3f& ey,
                const Vec3f& albedo, bool emitter, int id) {
    const auto local = [&](double x, double y) {
        return transform_point(m, origin[0] + x * ex[0] + y * ey[0], origin[1] + x * ex[1] + y * ey[1],
                               origin[2] + x * ex[2] + y * ey[2]);
    };
    const Vec3f a = local(-1, -1), b = local(1, -1), c = local(1, 1), d = local(-1, 1);
    // The world normal from the transformed corners (equal to the inverse transpose's).
    const Vec3f n = normalized(cross(sub(b, a), sub(d, a)));
    for (const std::array<Vec3f, 3>& corners : {std::array<Vec3f, 3>{a, b, c}, std::array<Vec3f, 3>{a, c, d}}) {
        SceneTriangle t{corners, n, albedo, emitter};
        t.id = id;
        scene.triangles.push_back(t);
    }
}

// Each rectangle and cube is one object of its own (ids 0, 1, … in the order they are added).
int next_id(const TriangleScene& scene) { return scene.triangles.empty() ? 0 : scene.triangles.back().id + 1; }

void add_rectangle(TriangleScene& scene, const Matrix& m, const Vec3f& albedo, bool emitter = false) {
    add_square(scene, m, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, albedo, emitter, next_id(scene));
}

void add_cube(TriangleScene& scene, const Matrix& m, const Vec3f& albedo) {
    const int id = next_id(scene);
    add_square(scene, m, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, albedo, false, id);    // +z
    add_square(scene, m, {0, 0, -1}, {0, 1, 0}, {1, 0, 0}, albedo, false, id);   // -z
    add_square(scene, m, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, albedo, false, id);    // +x
    add_square(scene, m, {-1, 0, 0}, {0, 0, 1}, {0, 1, 0}, albedo, false, id);   // -x
    add_square(scene, m, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, albedo, false, id);    // +y
    add_square(scene, m, {0, -1, 0}, {1, 0, 0}, {0, 0, 1}, albedo, false, id);   // -y
}

}  // namespace

const SceneInfo& cornell_box_info() {
    // L_max: nothing the camera sees is brighter than the light itself (max channel of L_e);
    // a single light sample reflected by the box tops stays below 2.
    static const SceneInfo info = [] {
        SceneInfo i{"cornell",
                    "Mitsuba 3's built-in Cornell box (mitsuba.cornell_box()), direct illumination from its ceiling "
                    "area light, rasterized with Vulkan (shadow maps for soft shadows)",
                    4, 18.387f, 256, 256};
        QuadLight light;
        light.radiance = {18.387, 13.9873, 6.75357};
        declare_split_shading(i, {light});
        return i;
    }();
    return info;
}

TriangleScene make_cornell_box() {
    TriangleScene scene;
    scene.info = cornell_box_info();
    const Vec3f white{0.885809, 0.698859, 0.666422};
    const Vec3f red{0.570068, 0.0430135, 0.0443706};
    const Vec3f green{0.105421, 0.37798, 0.076425};

    add_rectangle(scene, {{{1, 0, 0, 0}, {0, -4.37114e-08, 1, -1}, {0, -1, -4.37114e-08, 0}}}, white);  // floor
    add_rectangle(scene, {{{1, 0, 0, 0}, {0, -4.37114e-08, -1, 1}, {0, 1, -4.37114e-08, 0}}}, white);  // ceiling
    add_rectangle(scene, {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, -1}}}, white);                          // back
    add_rectangle(scene, {{{-4.37114e-08, 0, -1, 1}, {0, 1, 0, 0}, {1, 0, -4.37114e-08, 0}}}, green);  // green-wall
    add_rectangle(scene, {{{-4.37114e-08, 0, 1, -1}, {0, 1, 0, 0}, {-1, 0, -4.37114e-08, 0}}}, red);   // red-wall
    add_cube(scene, {{{0.286891, 0, -0.0877115, 0.335}, {0, 0.3, 0, -0.7}, {0.0877115, 0, 0.286891, 0.38}}},
             white);  // small-box
    add_cube(scene, {{{0.28491, 0, 0.0939491, -0.33}, {0, 0.61, 0, -0.4}, {-0.0939491, 0, 0.28491, -0.28}}},
             white);  // large-box

    // light: a white rectangle with an area emitter, radiance (18.387, 13.9873, 6.75357).
    const Matrix light{{{0.23, 0, 0, 0}, {0, -8.30516e-09, -0.19, 0.99}, {0, 0.19, -8.30516e-09, 0.01}}};
    add_rectangle(scene, light, white, true);
    QuadLight q;
    q.corner = transform_point(light, -1, -1, 0);
    q.edge_u = sub(transform_point(light, 1, -1, 0), q.corner);
    q.edge_v = sub(transform_point(light, -1, 1, 0), q.corner);
    q.normal = normalized(cross(q.edge_u, q.edge_v));
    q.radiance = {18.387, 13.9873, 6.75357};
    scene.lights = {q};

    // sensor: perspective, fov 39.3077 (fov_axis smaller), near 0.001, far 100, to_world
    // [[-1,0,0,0],[0,1,0,0],[0,0,-1,3.9]]: at (0, 0, 3.9) looking along local +z = world -z.
    // Mitsuba's film x runs along local -x = world +x, film y (down) along local -y = world -y.
    scene.camera.eye = {0, 0, 3.9};
    scene.camera.forward = {0, 0, -1};
    scene.camera.right = {1, 0, 0};
    scene.camera.up = {0, 1, 0};
    scene.camera.fov_degrees = 39.3077;
    scene.camera.near_clip = 0.001;
    scene.camera.far_clip = 100.0;
    return scene;
}

}  // namespace hab

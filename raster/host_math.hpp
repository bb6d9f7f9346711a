#pragma once
// The host's vector and transform math for scenes and cameras, in double precision on GLM: the
// one copy the Cornell box, scene files, meshes and the Vulkan host code use. Scenes store
// points as Vec3f (std::array<double, 3>, raster/vulkan_scene.hpp); these convert at the edge.
// Every operation keeps the order of floating-point operations of the hand-written copies it
// replaced, so scenes and images are the same bits: dot and cross are GLM's (the same
// products, summed left to right), `normalized` divides by the length (GLM's normalize
// multiplies by an inverse square root), a point transform is a row's dot product plus its
// translation (GLM's matrix-vector product sums the columns pairwise).
#include <array>

#include <glm/glm.hpp>

#include "raster/vulkan_scene.hpp"

namespace hab {

inline glm::dvec3 to_glm(const Vec3f& v) { return {v[0], v[1], v[2]}; }
inline Vec3f to_vec3(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

inline Vec3f add(const Vec3f& a, const Vec3f& b) { return to_vec3(to_glm(a) + to_glm(b)); }
inline Vec3f sub(const Vec3f& a, const Vec3f& b) { return to_vec3(to_glm(a) - to_glm(b)); }
inline double dot(const Vec3f& a, const Vec3f& b) { return glm::dot(to_glm(a), to_glm(b)); }
inline Vec3f cross(const Vec3f& a, const Vec3f& b) { return to_vec3(glm::cross(to_glm(a), to_glm(b))); }
inline double length(const Vec3f& a) { return glm::length(to_glm(a)); }
inline Vec3f normalized(const Vec3f& a) {
    const glm::dvec3 v = to_glm(a);
    return to_vec3(v / glm::length(v));
}

// An affine transform as scene files write it: the top three rows of a 4x4 matrix, row-major.
using Affine = std::array<std::array<double, 4>, 3>;
inline constexpr Affine kIdentityAffine{{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}};

// m · (x, y, z, 1)
inline Vec3f transform_point(const Affine& m, double x, double y, double z) {
    const glm::dvec3 p{x, y, z};
    Vec3f out{};
    for (int r = 0; r < 3; ++r) out[r] = glm::dot(glm::dvec3{m[r][0], m[r][1], m[r][2]}, p) + m[r][3];
    return out;
}

// The determinant of the linear part (negative: the transform mirrors).
inline double determinant(const Affine& m) {
    // glm::dmat3 is column-major: column c holds m[0..2][c].
    const glm::dmat3 linear{m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1], m[0][2], m[1][2], m[2][2]};
    return glm::determinant(linear);
}

// a · b (b first, then a).
inline Affine compose(const Affine& a, const Affine& b) {
    Affine out{};
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) {
            double v = c == 3 ? a[r][3] : 0.0;
            for (int k = 0; k < 3; ++k) v += a[r][k] * b[k][c];
            out[r][c] = v;
        }
    }
    return out;
}

}  // namespace hab

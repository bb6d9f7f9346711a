#pragma once
// The bounding volume hierarchy of the ray-cast pass (shaders/raycast.frag): a binned-SAH BVH
// over a scene's static triangles, built on the host and flattened into the two storage
// buffers the shader traverses with a short stack (animated triangles are tested one by one
// beside it, at the pixel's own time).
//
// It finds exactly the hits of testing every triangle in order: the nearest hit is the
// smallest t, and among equal t the lowest triangle index (what the in-order loop keeps), and
// no box can cull a triangle that the triangle test would report: every box is widened by
// Bvh::padding, far beyond float rounding of the ray parameter. The CPU functions below are the
// shader's arithmetic in the same order (float), the reference its tests compare against.
#include <array>
#include <cstdint>
#include <vector>

#include "shaders/shared_layout.h"

namespace hab {

using BvhPoint = std::array<float, 3>;

// A triangle's corners as the shader reads them (float, world space).
struct BvhTriangle {
    std::array<BvhPoint, 3> p;
};

// One node as the shader reads it: two vec4s, (lo, a) and (hi, count).
struct BvhNode {
    BvhPoint lo;
    int32_t a;      // leaf: first entry of Bvh::order; inner: the second child (the first is the next node)
    BvhPoint hi;
    int32_t count;  // leaf: its triangles (> 0); inner: -(split axis + 1)
};
static_assert(sizeof(BvhNode) == 32);

struct BvhBuildOptions {
    // Measured on lavapipe (bench_raycast's BVH shapes, side by side): leaves of up to 16 with a
    // traversal step of 2 triangle tests took 0.87 - 0.99x the time of up to 4 and 1 (Cornell
    // box and dense mesh, 256x256): a step of a SIMD lane's traversal loop (two texel fetches,
    // the stack) costs more than the SAH's classic one triangle test.
    int max_leaf_triangles = 16;  // a node with more is always split
    int bins = 16;                // SAH candidate planes per axis: bins - 1
    double traversal_cost = 2.0;  // SAH: a traversal step's cost in triangle tests
    int max_depth = HAB_BVH_MAX_DEPTH;  // levels below the root; the shader's stack holds max_depth + 2
};

struct Bvh {
    std::vector<BvhNode> nodes;   // nodes[0] is the root; empty when there is no triangle
    std::vector<uint32_t> order;  // the triangles (indices into the builder's input) in leaf order
    int depth = 0;                // levels below the root (<= max_depth)
    float padding = 0.0f;         // how far every box reaches beyond its triangles' corners
};

// The BVH over triangles[i] for every i in `which` (indices are kept: Bvh::order and the hits
// name triangles by their index in `triangles`). Deterministic: the same input, the same bytes.
Bvh build_bvh(const std::vector<BvhTriangle>& triangles, const std::vector<uint32_t>& which,
              const BvhBuildOptions& options = {});

// --- The shader's ray queries on the CPU (float, the same operations in the same order) ---

struct BvhRay {
    BvhPoint origin;
    BvhPoint direction;
};

struct BvhHit {
    int triangle = -1;  // -1: nothing hit
    float t = 0.0f;     // the ray parameter (t_max when nothing was hit)
    float u = 0.0f, v = 0.0f;  // barycentrics of corners 1 and 2
};

// Möller–Trumbore, both sides (raycast.frag's intersect_edges): the ray parameter or -1.
float intersect_triangle(const BvhRay& ray, const BvhTriangle& triangle, float& u, float& v);

// The nearest hit with t in (t_min, t_max) over triangles[i] for i in `which`, tested in order.
BvhHit nearest_hit_brute_force(const std::vector<BvhTriangle>& triangles, const std::vector<uint32_t>& which,
                               const BvhRay& ray, float t_min, float t_max);
// The same through the BVH (built over the same `which`).
BvhHit nearest_hit_bvh(const Bvh& bvh, const std::vector<BvhTriangle>& triangles, const BvhRay& ray, float t_min,
                       float t_max);
// Whether a triangle other than those in [skip_first, skip_end) is hit with t in (t_min, t_max).
bool occluded_brute_force(const std::vector<BvhTriangle>& triangles, const std::vector<uint32_t>& which,
                          const BvhRay& ray, float t_min, float t_max, int skip_first, int skip_end);
bool occluded_bvh(const Bvh& bvh, const std::vector<BvhTriangle>& triangles, const BvhRay& ray, float t_min,
                  float t_max, int skip_first, int skip_end);

}  // namespace hab

#include "raster/bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace hab {
namespace {

struct Box {
    BvhPoint lo{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                std::numeric_limits<float>::infinity()};
    BvhPoint hi{-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                -std::numeric_limits<float>::infinity()};

    void grow(const BvhPoint& p) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    void grow(const Box& b) {
        grow(b.lo);
        grow(b.hi);
    }
    bool empty() const { return lo[0] > hi[0]; }
    // Half the surface area (SAH compares ratios only).
    double half_area() const {
        if (empty()) return 0.0;
        const double x = double(hi[0]) - lo[0], y = double(hi[1]) - lo[1], z = double(hi[2]) - lo[2];
        return x * y + y * z + z * x;
    }
};

struct Builder {
    const std::vector<BvhTriangle>& triangles;
    const BvhBuildOptions& options;
    std::vector<Box> boxes;           // per input triangle
    std::vector<BvhPoint> centroids;  // per input triangle
    Bvh bvh;

    Box bounds(const uint32_t* first, const uint32_t* last) const {
        Box b;
        for (const uint32_t* i = first; i != last; ++i) b.grow(boxes[*i]);
        return b;
    }

    void make_leaf(size_t node, uint32_t* first, uint32_t* last) {
        BvhNode& n = bvh.nodes[node];
        n.a = static_cast<int32_t>(bvh.order.size());
        n.count = static_cast<int32_t>(last - first);
        bvh.order.insert(bvh.order.end(), first, last);
    }

    // Builds the subtree of node `node` over [first, last) (a range of the index array).
    void build(size_t node, uint32_t* first, uint32_t* last, int depth) {
        bvh.depth = std::max(bvh.depth, depth);
        const Box box = bounds(first, last);
        bvh.nodes[node].lo = box.lo;
        bvh.nodes[node].hi = box.hi;
        const size_t count = static_cast<size_t>(last - first);
        if (count <= 1 || depth >= options.max_depth) {
            make_leaf(node, first, last);
            return;
        }
        Box centroid_box;
        for (const uint32_t* i = first; i != last; ++i) centroid_box.grow(centroids[*i]);

        // The binned SAH split: the cheapest of bins - 1 planes on each axis.
        const int bins = std::max(2, options.bins);
        double best_cost = std::numeric_limits<double>::infinity();
        int best_axis = -1, best_plane = 0;
        std::vector<Box> bin_box(static_cast<size_t>(bins));
        std::vector<size_t> bin_count(static_cast<size_t>(bins));
        std::vector<double> right_area(static_cast<size_t>(bins));
        std::vector<size_t> right_count(static_cast<size_t>(bins));
        for (int axis = 0; axis < 3; ++axis) {
            const float lo = centroid_box.lo[static_cast<size_t>(axis)], hi = centroid_box.hi[static_cast<size_t>(axis)];
            if (!(hi > lo)) continue;
            std::fill(bin_box.begin(), bin_box.end(), Box{});
            std::fill(bin_count.begin(), bin_count.end(), 0);
            const double scale = bins / (double(hi) - lo);
            for (const uint32_t* i = first; i != last; ++i) {
                const int b = std::min(bins - 1, static_cast<int>((centroids[*i][static_cast<size_t>(axis)] - lo) * scale));
                bin_box[static_cast<size_t>(b)].grow(boxes[*i]);
                ++bin_count[static_cast<size_t>(b)];
            }
            Box right;
            size_t right_n = 0;
            for (int b = bins - 1; b > 0; --b) {
                right.grow(bin_box[static_cast<size_t>(b)]);
                right_n += bin_count[static_cast<size_t>(b)];
                right_area[static_cast<size_t>(b)] = right.half_area();
                right_count[static_cast<size_t>(b)] = right_n;
            }
            Box left;
            size_t left_n = 0;
            for (int plane = 1; plane < bins; ++plane) {  // left: bins [0, plane)
                left.grow(bin_box[static_cast<size_t>(plane - 1)]);
                left_n += bin_count[static_cast<size_t>(plane - 1)];
                if (left_n == 0 || right_count[static_cast<size_t>(plane)] == 0) continue;
                const double cost = left.half_area() * static_cast<double>(left_n) +
                                    right_area[static_cast<size_t>(plane)] *
                                        static_cast<double>(right_count[static_cast<size_t>(plane)]);
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = axis;
                    best_plane = plane;
                }
            }
        }
        // SAH, a traversal step costing options.traversal_cost triangle tests: split when cheaper
        // than the leaf.
        const double leaf_cost = box.half_area() * static_cast<double>(count);
        const double split_cost = options.traversal_cost * box.half_area() + best_cost;
        uint32_t* middle = nullptr;
        int axis = best_axis;
        if (best_axis >= 0 && (split_cost < leaf_cost || count > static_cast<size_t>(options.max_leaf_triangles))) {
            const float lo = centroid_box.lo[static_cast<size_t>(axis)], hi = centroid_box.hi[static_cast<size_t>(axis)];
            const double scale = bins / (double(hi) - lo);
            middle = std::stable_partition(first, last, [&](uint32_t i) {
                return std::min(bins - 1, static_cast<int>((centroids[i][static_cast<size_t>(axis)] - lo) * scale)) <
                       best_plane;
            });
        } else if (count > static_cast<size_t>(options.max_leaf_triangles)) {
            // Every centroid in one point: halves by index, so that leaves stay small.
            middle = first + count / 2;
            axis = 0;
        } else {
            make_leaf(node, first, last);
            return;
        }
        const size_t left_child = bvh.nodes.size();
        bvh.nodes.emplace_back();
        build(left_child, first, middle, depth + 1);
        const size_t right_child = bvh.nodes.size();
        bvh.nodes.emplace_back();
        build(right_child, middle, last, depth + 1);
        bvh.nodes[node].a = static_cast<int32_t>(right_child);
        bvh.nodes[node].count = -(axis + 1);
    }
};

// The shader's stand-in for a zero direction component: 1 / d stays finite, and (lo - o) / d
// is never 0 · inf (NaN).
float safe_direction(float d) {
    constexpr float kTiny = 1e-30f;
    if (std::abs(d) < kTiny) return d < 0.0f ? -kTiny : kTiny;
    return d;
}

struct RayInverse {
    BvhPoint inv;
    explicit RayInverse(const BvhRay& ray) {
        for (size_t k = 0; k < 3; ++k) inv[k] = 1.0f / safe_direction(ray.direction[k]);
    }
};

// Whether the ray meets the node's box with a parameter in [t_min, t_far] (raycast.frag's box_hit).
bool box_hit(const BvhNode& n, const BvhRay& ray, const RayInverse& r, float t_min, float t_far) {
    float enter = t_min, exit = t_far;
    for (size_t k = 0; k < 3; ++k) {
        const float t0 = (n.lo[k] - ray.origin[k]) * r.inv[k];
        const float t1 = (n.hi[k] - ray.origin[k]) * r.inv[k];
        enter = std::max(enter, std::min(t0, t1));
        exit = std::min(exit, std::max(t0, t1));
    }
    return enter <= exit;
}

BvhPoint sub(const BvhPoint& a, const BvhPoint& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
BvhPoint cross(const BvhPoint& a, const BvhPoint& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
float dot(const BvhPoint& a, const BvhPoint& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Visits the leaves whose boxes the ray meets within [t_min, far()], nearer child first;
// `leaf(first, count)` returns true to stop.
template <typename Far, typename Leaf>
void traverse(const Bvh& bvh, const BvhRay& ray, float t_min, Far far, Leaf leaf) {
    if (bvh.nodes.empty()) return;
    const RayInverse r(ray);
    int stack[HAB_BVH_MAX_DEPTH + 2];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const BvhNode& n = bvh.nodes[static_cast<size_t>(stack[--sp])];
        if (!box_hit(n, ray, r, t_min, far())) continue;
        if (n.count > 0) {
            if (leaf(n.a, n.count)) return;
            continue;
        }
        const int axis = -n.count - 1;
        const int first = static_cast<int>(&n - bvh.nodes.data()) + 1, second = n.a;
        const bool flip = ray.direction[static_cast<size_t>(axis)] < 0.0f;
        stack[sp++] = flip ? first : second;  // the far child waits
        stack[sp++] = flip ? second : first;
    }
}

}  // namespace

Bvh build_bvh(const std::vector<BvhTriangle>& triangles, const std::vector<uint32_t>& which,
              const BvhBuildOptions& options) {
    if (options.max_leaf_triangles < 1 || options.bins < 2 || options.max_depth < 0 ||
        options.max_depth > HAB_BVH_MAX_DEPTH || !(options.traversal_cost > 0.0) ||
        !std::isfinite(options.traversal_cost)) {
        throw std::invalid_argument("BVH: max_leaf_triangles >= 1, bins >= 2, a finite traversal_cost > 0 and "
                                    "max_depth in [0, " + std::to_string(HAB_BVH_MAX_DEPTH) + "] expected");
    }
    Builder builder{triangles, options, {}, {}, {}};
    builder.boxes.resize(triangles.size());
    builder.centroids.resize(triangles.size());
    float largest = 0.0f;
    for (const uint32_t i : which) {
        if (i >= triangles.size()) throw std::invalid_argument("BVH: triangle index " + std::to_string(i) + " out of range");
        for (const BvhPoint& p : triangles[i].p) {
            for (const float c : p) {
                if (!std::isfinite(c)) {
                    throw std::invalid_argument("BVH: triangle " + std::to_string(i) + " has a non-finite corner");
                }
                largest = std::max(largest, std::abs(c));
            }
        }
    }
    // Wider than the float rounding of any ray parameter in the scene (about 1e-7 of its
    // largest coordinate) by three orders of magnitude, so no box culls a reported hit.
    builder.bvh.padding = std::max(1e-4f * largest, 1e-30f);
    for (const uint32_t i : which) {
        Box b;
        for (const BvhPoint& p : triangles[i].p) b.grow(p);
        for (size_t k = 0; k < 3; ++k) {
            b.lo[k] -= builder.bvh.padding;
            b.hi[k] += builder.bvh.padding;
            builder.centroids[i][k] = 0.5f * (b.lo[k] + b.hi[k]);
        }
        builder.boxes[i] = b;
    }
    if (which.empty()) return builder.bvh;
    std::vector<uint32_t> indices = which;
    builder.bvh.nodes.emplace_back();
    builder.bvh.order.reserve(indices.size());
    builder.build(0, indices.data(), indices.data() + indices.size(), 0);
    return builder.bvh;
}

float intersect_triangle(const BvhRay& ray, const BvhTriangle& triangle, float& u, float& v) {
    const BvhPoint& o = ray.origin;
    const BvhPoint& d = ray.direction;
    const BvhPoint e1 = sub(triangle.p[1], triangle.p[0]);
    const BvhPoint e2 = sub(triangle.p[2], triangle.p[0]);
    const BvhPoint pv = cross(d, e2);
    const float det = dot(e1, pv);
    u = v = 0.0f;
    if (std::abs(det) < 1e-12f) return -1.0f;
    const float inv = 1.0f / det;
    const BvhPoint tv = sub(o, triangle.p[0]);
    const float bu = dot(tv, pv) * inv;
    if (bu < 0.0f || bu > 1.0f) return -1.0f;
    const BvhPoint qv = cross(tv, e1);
    const float bv = dot(d, qv) * inv;
    if (bv < 0.0f || bu + bv > 1.0f) return -1.0f;
    u = bu;
    v = bv;
    return dot(e2, qv) * inv;
}

namespace {

// The in-order loop's rule: a hit replaces the best when nearer, or as near with a lower index.
void consider(const std::vector<BvhTriangle>& triangles, uint32_t i, const BvhRay& ray, float t_min, BvhHit& best) {
    float u = 0.0f, v = 0.0f;
    const float t = intersect_triangle(ray, triangles[i], u, v);
    const int tri = static_cast<int>(i);
    if (t > t_min && (t < best.t || (t == best.t && best.triangle >= 0 && tri < best.triangle))) {
        best = {tri, t, u, v};
    }
}

}  // namespace

BvhHit nearest_hit_brute_force(const std::vector<BvhTriangle>& triangles, const std::vector<uint32_t>& which,
                               const BvhRay& ray, float t_min, float t_max) {
    BvhHit best{-1, t_max, 0.0f, 0.0f};
    for (const uint32_t i : which) {
        float u = 0.0f, v = 0.0f;
        const float t = intersect_triangle(ray, triangles[i], u, v);
        if (t > t_min && t < best.t) best = {static_cast<int>(i), t, u, v};
    }
    return best;
}

BvhHit nearest_hit_bvh(const Bvh& bvh, const std::vector<BvhTriangle>& triangles, const BvhRay& ray, float t_min,
                       float t_max) {
    BvhHit best{-1, t_max, 0.0f, 0.0f};
    traverse(bvh, ray, t_min, [&] { return best.t; },
             [&](int first, int count) {
                 for (int k = first; k < first + count; ++k) consider(triangles, bvh.order[static_cast<size_t>(k)], ray, t_min, best);
                 return false;
             });
    return best;
}

bool occluded_brute_force(const std::vector<BvhTriangle>& triangles, const std::vector<uint32_t>& which,
                          const BvhRay& ray, float t_min, float t_max, int skip_first, int skip_end) {
    for (const uint32_t i : which) {
        const int tri = static_cast<int>(i);
        if (tri >= skip_first && tri < skip_end) continue;
        float u = 0.0f, v = 0.0f;
        const float t = intersect_triangle(ray, triangles[i], u, v);
        if (t > t_min && t < t_max) return true;
    }
    return false;
}

bool occluded_bvh(const Bvh& bvh, const std::vector<BvhTriangle>& triangles, const BvhRay& ray, float t_min,
                  float t_max, int skip_first, int skip_end) {
    bool hit = false;
    traverse(bvh, ray, t_min, [&] { return t_max; },
             [&](int first, int count) {
                 for (int k = first; k < first + count; ++k) {
                     const int tri = static_cast<int>(bvh.order[static_cast<size_t>(k)]);
                     if (tri >= skip_first && tri < skip_end) continue;
                     float u = 0.0f, v = 0.0f;
                     const float t = intersect_triangle(ray, triangles[static_cast<size_t>(tri)], u, v);
                     if (t > t_min && t < t_max) {
                         hit = true;
                         return true;
                     }
                 }
                 return false;
             });
    return hit;
}

}  // namespace hab

#version 460
// Ray-cast pass: each target pixel has its own t_i (the per-pixel stream: one sequence per
// pixel: uploaded from the host sampler, or computed here from the pixel's seed words for the Sobol
// sampler), so no single projection jitter serves the pass. The
// view ray (from the pixel's lens point, through its focus-plane point) and the shadow rays are
// traced against the same triangle list the raster pass draws, animated objects at the pixel's
// own time tau (the same object_pose as the raster pass's vertex shader).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "sobol.glsl"

layout(location = 0) out vec4 out_radiance_depth;

// This pixel's object poses (HAB_FLAG_MOTION).
mat3 g_pose_m[HAB_MAX_OBJECTS];
vec3 g_pose_t[HAB_MAX_OBJECTS];

// The BVH of the static triangles (raster/bvh.hpp): node n is (lo, a) and (hi, count) at
// texels 2n, 2n + 1 of bvh_nodes; a leaf (count > 0) holds entries a .. a + count - 1 of
// bvh_triangles, each (p0, triangle index) (e1) (e2) in three texels; an inner node's first
// child is n + 1, its second a, and -count - 1 its split axis. After the BVH's bvh_static_entries()
// entries come the bvh_animated_triangles() animated triangles (their index in p0.w), tested one by one.
// Texel buffers (R32G32B32A32_UINT: the words bit for bit, floats through uintBitsToFloat), not
// storage buffers: lavapipe (Mesa 22.3) loads a storage buffer lane by lane with a bounds check
// each, a texel fetch as one gather; the pass is 3x faster so (bench_raycast). The vertex
// buffer and the pixels' samples are read through texel views too, for the same reason.
layout(set = 0, binding = 6) uniform usamplerBuffer bvh_nodes;
layout(set = 0, binding = 7) uniform usamplerBuffer bvh_triangles;
layout(set = 0, binding = 8) uniform usamplerBuffer vertex_words;  // the vertex buffer: 5 texels per Vertex

vec4 node_texel(int k) { return uintBitsToFloat(texelFetch(bvh_nodes, k)); }
vec4 bvh_texel(int k) { return uintBitsToFloat(texelFetch(bvh_triangles, k)); }
int bvh_entry_triangle(int k) { return int(texelFetch(bvh_triangles, 3 * k).w); }
// Member m of vertex i (the order of struct Vertex: position, normal, albedo, uv, info).
vec4 vertex_texel(int i, int m) { return uintBitsToFloat(texelFetch(vertex_words, 5 * i + m)); }
ivec4 vertex_info(int i) { return ivec4(texelFetch(vertex_words, 5 * i + 4)); }

// t_i[k] of this pixel: computed from its seed words at `entry` (HAB_FLAG_DEVICE_SOBOL), or
// read from its uploaded samples at `entry`.
uint g_sample_index;  // i of this fragment's tile
uint seed_word(int entry, int w) { return texelFetch(pixel_t, entry + w / 4)[w % 4]; }
float sample_t(int entry, int k) {
    if (pass_has(HAB_FLAG_DEVICE_SOBOL)) {
        int groups = (sample_dimensions() + 3) / 4;
        return sobol_coordinate(g_sample_index, k, seed_word(entry, k / 4), seed_word(entry, groups + k));
    }
    vec4 v = pixel_samples(entry + k / 4);
    return v[k % 4];
}
float sample_t_or_0(int entry, int k) { return k < sample_dimensions() ? sample_t(entry, k) : 0.0; }

void triangle_corners(int tri, out vec3 p0, out vec3 p1, out vec3 p2) {
    p0 = vertex_texel(3 * tri, 0).xyz;
    p1 = vertex_texel(3 * tri + 1, 0).xyz;
    p2 = vertex_texel(3 * tri + 2, 0).xyz;
    int object = vertex_info(3 * tri).y;
    if (object >= 0) {
        p0 = g_pose_t[object] + g_pose_m[object] * p0;
        p1 = g_pose_t[object] + g_pose_m[object] * p1;
        p2 = g_pose_t[object] + g_pose_m[object] * p2;
    }
}

// Möller–Trumbore, both sides, on the corner p0 and the edges e1 = p1 - p0, e2 = p2 - p0;
// returns the ray parameter or -1, and the barycentrics (b1, b2) of corners 1 and 2 (the CPU
// reference is intersect_triangle in raster/bvh.cpp).
float intersect_edges(vec3 o, vec3 d, vec3 p0, vec3 e1, vec3 e2, out vec2 bary) {
    vec3 pv = cross(d, e2);
    float det = dot(e1, pv);
    bary = vec2(0.0);
    if (abs(det) < 1e-12) return -1.0;
    float inv = 1.0 / det;
    vec3 tv = o - p0;
    float u = dot(tv, pv) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    vec3 qv = cross(tv, e1);
    float v = dot(d, qv) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    bary = vec2(u, v);
    return dot(e2, qv) * inv;
}

// Triangle tri of the vertex buffer, posed at this pixel's time when animated.
float intersect_triangle(vec3 o, vec3 d, int tri, out vec2 bary) {
    vec3 p0, p1, p2;
    triangle_corners(tri, p0, p1, p2);
    return intersect_edges(o, d, p0, p1 - p0, p2 - p0, bary);
}

// Whether the ray meets the box [lo, hi] with a parameter in [t_min, t_far]; inv = 1 / d with
// no zero component (safe_inverse).
bool box_hit(vec3 lo, vec3 hi, vec3 o, vec3 inv, float t_min, float t_far) {
    vec3 t0 = (lo - o) * inv;
    vec3 t1 = (hi - o) * inv;
    vec3 near = min(t0, t1);
    vec3 far = max(t0, t1);
    float enter = max(max(t_min, near.x), max(near.y, near.z));
    float exit = min(min(t_far, far.x), min(far.y, far.z));
    return enter <= exit;
}

vec3 safe_inverse(vec3 d) {
    const float tiny = 1e-30;
    vec3 s = vec3(abs(d.x) < tiny ? (d.x < 0.0 ? -tiny : tiny) : d.x, abs(d.y) < tiny ? (d.y < 0.0 ? -tiny : tiny) : d.y,
                  abs(d.z) < tiny ? (d.z < 0.0 ? -tiny : tiny) : d.z);
    return 1.0 / s;
}

// The in-order loop's rule, kept in any order: nearer, or as near with a lower index.
void keep_nearest(int tri, float t, vec2 b, float t_min, inout int best, inout float t_hit, inout vec2 bary) {
    if (t > t_min && (t < t_hit || (t == t_hit && best >= 0 && tri < best))) {
        t_hit = t;
        best = tri;
        bary = b;
    }
}

// Nearest triangle hit by the ray with t in (t_min, t_max), or -1: the smallest t, and among
// equal t the lowest triangle index, whether through the BVH or testing every triangle.
int trace_nearest(vec3 o, vec3 d, float t_min, float t_max, out float t_hit, out vec2 bary) {
    int best = -1;
    t_hit = t_max;
    bary = vec2(0.0);
    if (bvh_node_count() == 0 || pass_has(HAB_FLAG_BRUTE_FORCE)) {
        for (int tri = 0; tri < triangle_count(); ++tri) {
            vec2 b;
            float t = intersect_triangle(o, d, tri, b);
            if (t > t_min && t < t_hit) {
                t_hit = t;
                best = tri;
                bary = b;
            }
        }
        return best;
    }
    for (int k = bvh_static_entries(); k < bvh_static_entries() + bvh_animated_triangles(); ++k) {
        int tri = bvh_entry_triangle(k);
        vec2 b;
        float t = intersect_triangle(o, d, tri, b);
        keep_nearest(tri, t, b, t_min, best, t_hit, bary);
    }
    vec3 inv = safe_inverse(d);
    int stack[HAB_BVH_MAX_DEPTH + 2];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        int n = stack[--sp];
        vec4 lo = node_texel(2 * n), hi = node_texel(2 * n + 1);
        if (!box_hit(lo.xyz, hi.xyz, o, inv, t_min, t_hit)) continue;
        int a = floatBitsToInt(lo.w), count = floatBitsToInt(hi.w);
        if (count > 0) {
            for (int k = a; k < a + count; ++k) {
                vec4 p0 = bvh_texel(3 * k);
                vec2 b;
                float t = intersect_edges(o, d, p0.xyz, bvh_texel(3 * k + 1).xyz, bvh_texel(3 * k + 2).xyz, b);
                keep_nearest(floatBitsToInt(p0.w), t, b, t_min, best, t_hit, bary);
            }
        } else {
            bool flip = d[-count - 1] < 0.0;
            stack[sp++] = flip ? n + 1 : a;  // the far child waits
            stack[sp++] = flip ? a : n + 1;
        }
    }
    return best;
}

// Whether anything but light l's own emitter lies on the segment o + t d, t in (t_min, t_max).
bool occluded(int l, vec3 o, vec3 d, float t_min, float t_max) {
    int skip_first = scene.lights[l].info.x, skip_end = skip_first + scene.lights[l].info.y;
    if (bvh_node_count() == 0 || pass_has(HAB_FLAG_BRUTE_FORCE)) {
        for (int tri = 0; tri < triangle_count(); ++tri) {
            if (tri == skip_first && skip_end > skip_first) {
                tri = skip_end - 1;
                continue;
            }
            vec2 b;
            float t = intersect_triangle(o, d, tri, b);
            if (t > t_min && t < t_max) return true;
        }
        return false;
    }
    for (int k = bvh_static_entries(); k < bvh_static_entries() + bvh_animated_triangles(); ++k) {
        int tri = bvh_entry_triangle(k);
        if (tri >= skip_first && tri < skip_end) continue;
        vec2 b;
        float t = intersect_triangle(o, d, tri, b);
        if (t > t_min && t < t_max) return true;
    }
    vec3 inv = safe_inverse(d);
    int stack[HAB_BVH_MAX_DEPTH + 2];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        int n = stack[--sp];
        vec4 lo = node_texel(2 * n), hi = node_texel(2 * n + 1);
        if (!box_hit(lo.xyz, hi.xyz, o, inv, t_min, t_max)) continue;
        int a = floatBitsToInt(lo.w), count = floatBitsToInt(hi.w);
        if (count > 0) {
            for (int k = a; k < a + count; ++k) {
                vec4 p0 = bvh_texel(3 * k);
                int tri = floatBitsToInt(p0.w);
                if (tri >= skip_first && tri < skip_end) continue;
                vec2 b;
                float t = intersect_edges(o, d, p0.xyz, bvh_texel(3 * k + 1).xyz, bvh_texel(3 * k + 2).xyz, b);
                if (t > t_min && t < t_max) return true;
            }
        } else {
            bool flip = d[-count - 1] < 0.0;
            stack[sp++] = flip ? n + 1 : a;
            stack[sp++] = flip ? a : n + 1;
        }
    }
    return false;
}

// A shadow ray from p to the light point, stopped short of both ends.
float light_point_visibility(int l, int j, vec3 p, vec3 n, vec3 y) {
    vec3 to_light = y - p;
    float r = length(to_light);
    return occluded(l, p, to_light / r, 1e-4 * r, r * (1.0 - 1e-4)) ? 0.0 : 1.0;
}

#include "direct_lighting.glsl"

void main() {
    // Tile k of the rendering is sample first_tile_sample() + k of the region.
    ivec2 fragment = ivec2(gl_FragCoord.xy);
    ivec2 region_size = ivec2(region_width(), region_height());
    ivec2 tile_xy = fragment / region_size;
    int tile = tile_xy.y * tiles_per_row() + tile_xy.x;
    if (tile >= tile_count()) discard;
    ivec2 target_pixel = region_origin() + (fragment - tile_xy * region_size);
    if (masked_out(target_pixel)) discard;
    g_sample_index = first_tile_sample() + uint(tile);
    // The pixel's seed words (one set for every sample), or its uploaded t_i of this sample.
    int t_entry = pass_has(HAB_FLAG_DEVICE_SOBOL) ? region_index(target_pixel)
                                                  : tile * region_size.x * region_size.y + region_index(target_pixel);
    int entry = t_entry * t_entry_stride();
    if (pass_has(HAB_FLAG_DEBUG_T)) {
        int k = pass_has(HAB_FLAG_DEBUG_T_HIGH) ? 4 : 0;
        out_radiance_depth = vec4(sample_t_or_0(entry, k), sample_t_or_0(entry, k + 1), sample_t_or_0(entry, k + 2),
                                  sample_t_or_0(entry, k + 3));
        return;
    }
    vec2 t = vec2(sample_t(entry, 0), sample_t(entry, 1));
    if (pass_has(HAB_FLAG_MOTION)) {
        float tau = sample_t(entry, time_dimension());
        for (int k = 0; k < object_count(); ++k) {
            mat3 nm;
            object_pose(k, tau, g_pose_m[k], nm, g_pose_t[k]);
        }
    }
    vec2 film = film_point(target_pixel, t.xy);
    vec3 o = scene.eye.xyz;
    if (scene.lens.x > 0.0) {
        // Thin lens: from the lens point through the pinhole ray's point on the focus plane.
        vec2 disk = scene.lens.x * concentric_disk(vec2(sample_t(entry, lens_dimension()), sample_t(entry, lens_dimension() + 1)));
        o = scene.eye.xyz + disk.x * scene.right.xyz + disk.y * scene.up.xyz;
    }
    vec3 d = view_direction(film, o);
    float t_hit;
    vec2 bary;
    int tri = trace_nearest(o, d, 0.0, 1e30, t_hit, bary);
    vec4 result = vec4(0.0);
    if (tri >= 0) {
        vec3 p = o + t_hit * d;
        Vertex v = Vertex(vertex_texel(3 * tri, 0), vertex_texel(3 * tri, 1), vertex_texel(3 * tri, 2),
                          vertex_texel(3 * tri, 3), vertex_info(3 * tri));
        vec3 n = v.normal.xyz;
        if (v.info.y >= 0) {
            mat3 m, nm;
            vec3 tr;
            object_pose(v.info.y, sample_t(entry, time_dimension()), m, nm, tr);
            n = normalize(nm * n);
        }
        vec3 radiance = vec3(0.0);
        if (v.albedo.w > 0.5 && dot(n, -d) > 0.0 && light_selected(v.info.z)) radiance += scene.lights[v.info.z].radiance.rgb;
        if (pass_has(HAB_FLAG_LIGHT) && v.albedo.w < 0.5) {
            vec3 albedo = v.albedo.rgb;
            if (v.info.x >= 0) {
                vec2 uv = (1.0 - bary.x - bary.y) * v.uv.xy + bary.x * vertex_texel(3 * tri + 1, 3).xy +
                          bary.y * vertex_texel(3 * tri + 2, 3).xy;
                albedo = surface_albedo(albedo, v.info.x, uv);
            }
            vec2 light_t = vec2(sample_t(entry, light_dimension()), sample_t(entry, light_dimension() + 1));
            vec3 reflected;
            radiance += direct_lighting(p, n, albedo, light_t, reflected);
        }
        if (pass_has(HAB_FLAG_DEBUG_NAN) && ((target_pixel.x + target_pixel.y) & 1) == 1) {
            radiance = vec3(uintBitsToFloat(0x7fc00000u));
        }
        result = vec4(radiance, dot(p - scene.eye.xyz, scene.forward.xyz));
    }
    out_radiance_depth = result;
}

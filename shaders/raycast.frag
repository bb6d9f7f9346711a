#version 460
// Ray-cast pass: each target pixel has its own t_i (the per-pixel stream: one sequence per
// pixel, uploaded from the host sampler), so no single projection jitter serves the pass. The
// view ray (from the pixel's lens point, through its focus-plane point) and the shadow rays are
// traced against the same triangle list the raster pass draws, animated objects at the pixel's
// own time tau (the same object_pose as the raster pass's vertex shader).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) out vec4 out_radiance_depth;

// This pixel's object poses (HAB_FLAG_MOTION).
mat3 g_pose_m[HAB_MAX_OBJECTS];
vec3 g_pose_t[HAB_MAX_OBJECTS];

float sample_t(int entry, int k) {
    vec4 v = pixel_t[entry + k / 4];
    return v[k % 4];
}

void triangle_corners(int tri, out vec3 p0, out vec3 p1, out vec3 p2) {
    p0 = vertices[3 * tri].position.xyz;
    p1 = vertices[3 * tri + 1].position.xyz;
    p2 = vertices[3 * tri + 2].position.xyz;
    int object = vertices[3 * tri].info.y;
    if (object >= 0) {
        p0 = g_pose_t[object] + g_pose_m[object] * p0;
        p1 = g_pose_t[object] + g_pose_m[object] * p1;
        p2 = g_pose_t[object] + g_pose_m[object] * p2;
    }
}

// Möller–Trumbore, both sides; returns the ray parameter or -1, and the barycentrics (b1, b2)
// of corners 1 and 2.
float intersect_triangle(vec3 o, vec3 d, int tri, out vec2 bary) {
    vec3 p0, p1, p2;
    triangle_corners(tri, p0, p1, p2);
    vec3 e1 = p1 - p0;
    vec3 e2 = p2 - p0;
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

// Nearest triangle hit by the ray with t in (t_min, t_max), or -1.
int trace_nearest(vec3 o, vec3 d, float t_min, float t_max, out float t_hit, out vec2 bary) {
    int best = -1;
    t_hit = t_max;
    bary = vec2(0.0);
    for (int tri = 0; tri < scene.image.z; ++tri) {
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

// Whether anything but light l's own emitter lies on the segment o + t d, t in (t_min, t_max).
bool occluded(int l, vec3 o, vec3 d, float t_min, float t_max) {
    int skip_first = scene.lights[l].info.x, skip_end = skip_first + scene.lights[l].info.y;
    for (int tri = 0; tri < scene.image.z; ++tri) {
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

void main() {
    ivec2 target_pixel = ivec2(gl_FragCoord.xy);
    if (masked_out(target_pixel)) discard;
    int entry = (pc.control.z + region_index(target_pixel)) * scene.counts.w;
    vec4 t = pixel_t[entry];
    if ((pc.control.y & HAB_FLAG_DEBUG_T) != 0) {
        out_radiance_depth = t;
        return;
    }
    if ((pc.control.y & HAB_FLAG_MOTION) != 0) {
        float tau = sample_t(entry, scene.dims.z);
        for (int k = 0; k < scene.counts.y; ++k) {
            mat3 nm;
            object_pose(k, tau, g_pose_m[k], nm, g_pose_t[k]);
        }
    }
    vec2 film = film_point(target_pixel, t.xy);
    vec3 o = scene.eye.xyz;
    if (scene.lens.x > 0.0) {
        // Thin lens: from the lens point through the pinhole ray's point on the focus plane.
        vec2 disk = scene.lens.x * concentric_disk(vec2(sample_t(entry, scene.dims.y), sample_t(entry, scene.dims.y + 1)));
        o = scene.eye.xyz + disk.x * scene.right.xyz + disk.y * scene.up.xyz;
    }
    vec3 d = view_direction(film, o);
    float t_hit;
    vec2 bary;
    int tri = trace_nearest(o, d, 0.0, 1e30, t_hit, bary);
    vec4 result = vec4(0.0);
    if (tri >= 0) {
        vec3 p = o + t_hit * d;
        Vertex v = vertices[3 * tri];
        vec3 n = v.normal.xyz;
        if (v.info.y >= 0) {
            mat3 m, nm;
            vec3 tr;
            object_pose(v.info.y, sample_t(entry, scene.dims.z), m, nm, tr);
            n = normalize(nm * n);
        }
        vec3 radiance = vec3(0.0);
        if (v.albedo.w > 0.5 && dot(n, -d) > 0.0 && light_selected(v.info.z)) radiance += scene.lights[v.info.z].radiance.rgb;
        if ((pc.control.y & HAB_FLAG_LIGHT) != 0 && v.albedo.w < 0.5) {
            vec3 albedo = v.albedo.rgb;
            if (v.info.x >= 0) {
                vec2 uv = (1.0 - bary.x - bary.y) * v.uv.xy + bary.x * vertices[3 * tri + 1].uv.xy +
                          bary.y * vertices[3 * tri + 2].uv.xy;
                albedo = surface_albedo(albedo, v.info.x, uv);
            }
            vec2 light_t = vec2(sample_t(entry, scene.dims.x), sample_t(entry, scene.dims.x + 1));
            for (int l = 0; l < scene.counts.x; ++l) {
                if (!light_selected(l)) continue;
                int k = light_splitting(l);
                vec3 sum = vec3(0.0);
                for (int j = 0; j < k; ++j) {
                    vec3 y = light_point_of(l, light_t, j);
                    vec3 to_light = y - p;
                    float r = length(to_light);
                    if (dot(n, to_light) > 0.0 && !occluded(l, p, to_light / r, 1e-4 * r, r * (1.0 - 1e-4))) {
                        sum += direct_light(l, p, n, albedo, y);
                    }
                }
                radiance += sum / float(k);
            }
        }
        if ((pc.control.y & HAB_FLAG_DEBUG_NAN) != 0 && ((target_pixel.x + target_pixel.y) & 1) == 1) {
            radiance = vec3(uintBitsToFloat(0x7fc00000u));
        }
        result = vec4(radiance, dot(p - scene.eye.xyz, scene.forward.xyz));
    }
    out_radiance_depth = result;
}

// Bindings and functions shared by the shaders (GL_GOOGLE_include_directive).
#ifndef HAB_COMMON_GLSL
#define HAB_COMMON_GLSL

#include "shared_layout.h"

layout(std430, set = 0, binding = 0) readonly buffer Vertices { Vertex vertices[]; };
layout(std140, set = 0, binding = 1) uniform Scene { SceneUniforms scene; };
layout(push_constant) uniform Push { PassConstants pc; };
layout(std430, set = 0, binding = 3) readonly buffer PixelSamples { vec4 pixel_t[]; };
layout(std430, set = 0, binding = 4) readonly buffer PixelMask { uint pixel_mask[]; };

const float kPi = 3.14159265358979323846;

// The shadow cube of a light point: face f looks along +axis (f even) or -axis (f odd), axis
// f / 2, with a 90 degree frustum. Lookups select the face by the major axis of the direction,
// so rendering and lookup use exactly this one mapping.
vec4 shadow_face_clip(int face, vec3 d) {
    int axis = face / 2;
    float s = (face % 2 == 0) ? 1.0 : -1.0;
    float w = s * d[axis];
    float x = d[(axis + 1) % 3];
    float y = d[(axis + 2) % 3];
    float n = scene.shadow.x, f = scene.shadow.y;
    float z = (w - n) * f / (f - n);
    return vec4(x, y, z, w);
}

int shadow_face_of(vec3 d) {
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) return d.x >= 0.0 ? 0 : 1;
    if (a.y >= a.z) return d.y >= 0.0 ? 2 : 3;
    return d.z >= 0.0 ? 4 : 5;
}

// Direct illumination from one light sample y: albedo/π · L_e · cosθ · cosθ' / r² · A.
vec3 direct_light(vec3 p, vec3 n, vec3 albedo, vec3 y) {
    vec3 to_light = y - p;
    float r2 = dot(to_light, to_light);
    float r = sqrt(r2);
    vec3 w = to_light / r;
    float cos_surface = max(dot(n, w), 0.0);
    float cos_light = max(-dot(scene.light_normal.xyz, w), 0.0);
    return albedo / kPi * scene.light_radiance.rgb * (cos_surface * cos_light / r2 * scene.light_normal.w);
}

int light_splitting() { return int(scene.light_edge_u.w) * int(scene.light_edge_v.w); }

// Light sample j of the k = k_u · k_v stratified samples (splitting) of (t2, t3): stratum
// (j mod k_u, j div k_u) of the light's k_u x k_v grid, at the same offset (t2, t3) in each.
vec3 light_point_of(vec2 u, int j) {
    int ku = int(scene.light_edge_u.w);
    float kv = scene.light_edge_v.w;
    vec2 s = vec2((float(j % ku) + u.x) / float(ku), (float(j / ku) + u.y) / kv);
    return scene.light_corner.xyz + s.x * scene.light_edge_u.xyz + s.y * scene.light_edge_v.xyz;
}

// The view ray direction through film point `film` (pixel units) of the W x H camera.
vec3 film_direction(vec2 film) {
    vec2 ndc = 2.0 * film / vec2(scene.image.xy) - 1.0;
    return normalize(scene.forward.xyz + ndc.x * scene.right.w * scene.right.xyz - ndc.y * scene.up.w * scene.up.xyz);
}

// Möller–Trumbore, both sides; returns the ray parameter or -1.
float intersect_triangle(vec3 o, vec3 d, int tri) {
    vec3 p0 = vertices[3 * tri].position.xyz;
    vec3 e1 = vertices[3 * tri + 1].position.xyz - p0;
    vec3 e2 = vertices[3 * tri + 2].position.xyz - p0;
    vec3 pv = cross(d, e2);
    float det = dot(e1, pv);
    if (abs(det) < 1e-12) return -1.0;
    float inv = 1.0 / det;
    vec3 tv = o - p0;
    float u = dot(tv, pv) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    vec3 qv = cross(tv, e1);
    float v = dot(d, qv) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    return dot(e2, qv) * inv;
}

// Nearest triangle hit by the ray with t in (t_min, t_max), or -1.
int trace_nearest(vec3 o, vec3 d, float t_min, float t_max, out float t_hit) {
    int best = -1;
    t_hit = t_max;
    for (int tri = 0; tri < scene.image.z; ++tri) {
        float t = intersect_triangle(o, d, tri);
        if (t > t_min && t < t_hit) {
            t_hit = t;
            best = tri;
        }
    }
    return best;
}

// Whether an occluder (non-emitting triangle) lies on the segment o + t d, t in (t_min, t_max).
bool occluded(vec3 o, vec3 d, float t_min, float t_max) {
    for (int tri = 0; tri < scene.image.w; ++tri) {
        float t = intersect_triangle(o, d, tri);
        if (t > t_min && t < t_max) return true;
    }
    return false;
}

bool masked_out(ivec2 target_pixel) {
    if ((pc.control.y & HAB_FLAG_MASK) == 0) return false;
    return pixel_mask[target_pixel.y * pc.target.w + target_pixel.x] == 0u;
}

#endif

// Bindings and functions shared by the shaders (GL_GOOGLE_include_directive).
#ifndef HAB_COMMON_GLSL
#define HAB_COMMON_GLSL

#include "shared_layout.h"

layout(std430, set = 0, binding = 0) readonly buffer Vertices { Vertex vertices[]; };
layout(std140, set = 0, binding = 1) uniform Scene { SceneUniforms scene; };
layout(push_constant) uniform Push { PassConstants pc; };
// The ray-cast pass's per-pixel samples t_i (vec4s; a texel buffer, see raycast.frag).
layout(set = 0, binding = 3) uniform usamplerBuffer pixel_t;
vec4 pixel_samples(int k) { return uintBitsToFloat(texelFetch(pixel_t, k)); }
layout(std430, set = 0, binding = 4) readonly buffer PixelMask { uint pixel_mask[]; };
layout(std430, set = 0, binding = 5) readonly buffer Texels { float texels[]; };  // rgb per texel, row-major

const float kPi = 3.14159265358979323846;

// The packed fields of the scene uniforms and the push constants by name (shared_layout.h
// documents each vector): shaders read them only through these.
int light_count() { return scene.counts.x; }
int object_count() { return scene.counts.y; }
int selected_light() { return scene.counts.z; }  // -1: every light
int t_entry_stride() { return scene.counts.w; }  // vec4s per entry of the per-pixel t buffer
ivec2 camera_size() { return scene.image.xy; }   // W, H of the unpadded image
int triangle_count() { return scene.image.z; }
int light_dimension() { return scene.dims.x; }   // the first of two; -1 when absent
int lens_dimension() { return scene.dims.y; }    // the first of two; -1 when absent
int time_dimension() { return scene.dims.z; }    // -1 when absent
int sample_dimensions() { return scene.dims.w; }  // d
uint sobol_nibble(int k, int d) { return uint(scene.sobol_nibbles[k][d]); }  // of Sobol' dimension d
float shadow_near() { return scene.shadow.x; }
float shadow_bias_texels() { return scene.shadow.z; }
float shadow_resolution() { return scene.shadow.w; }
int bvh_node_count() { return scene.bvh.x; }        // 0: test every triangle
int bvh_static_entries() { return scene.bvh.y; }    // the BVH's triangle entries; the animated ones follow
int bvh_animated_triangles() { return scene.bvh.z; }
bool pass_has(int flag) { return (pc.control.y & flag) != 0; }  // HAB_FLAG_* of this pass
ivec2 region_origin() { return pc.target.xy; }
int film_stride() { return pc.target.z; }  // padded pixels per target pixel
int region_width() { return pc.target.w; }
int region_height() { return pc.control.x; }
uint first_tile_sample() { return uint(pc.control.w); }  // ray-cast passes: i of tile 0
int tiles_per_row() { return int(pc.pass_sample.x); }   // ray-cast passes
int tile_count() { return int(pc.pass_sample.y); }      // ray-cast passes
vec2 pass_light_sample() { return pc.pass_sample.xy; }  // t_i[2], t_i[3]
float pass_time() { return pc.pass_sample.z; }          // tau
vec2 pass_film_offset() { return vec2(pc.pass_sample.w, pc.eye.w); }  // t_i[0], t_i[1]
// Shadow passes: the light, its light sample and the cube face being rendered.
int shadow_pass_light() { return pc.target.x; }
int shadow_pass_sample() { return pc.target.y; }
int shadow_pass_face() { return pc.target.z; }
int shadow_pass_layer() { return pc.control.w; }
int target_layer() { return pc.control.z; }  // raster passes: the layer of the submission's rendering
// Raster passes: the shadow atlas layer of this pass's first light sample (light l's sample j
// is in layer shadow_layer_base() + the light's first sample + j).
int shadow_layer_base() { return pc.control.w; }

// The shadow cube of a light point: face f looks along +axis (f even) or -axis (f odd), axis
// f / 2, with a 90 degree frustum. Lookups select the face by the major axis of the direction,
// so rendering and lookup use exactly this one mapping. Depth is reversed with no far plane:
// z = near, so the stored depth is near / w (1 at the near plane, towards 0 far away; a face
// is cleared to 0, no occluder), which keeps float's relative precision at every distance.
vec4 shadow_face_clip(int face, vec3 d) {
    int axis = face / 2;
    float s = (face % 2 == 0) ? 1.0 : -1.0;
    float w = s * d[axis];
    float x = d[(axis + 1) % 3];
    float y = d[(axis + 2) % 3];
    return vec4(x, y, shadow_near(), w);
}

int shadow_face_of(vec3 d) {
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) return d.x >= 0.0 ? 0 : 1;
    if (a.y >= a.z) return d.y >= 0.0 ? 2 : 3;
    return d.z >= 0.0 ? 4 : 5;
}

// Whether light `l` contributes to this render (all lights, or only the selected one).
bool light_selected(int l) { return selected_light() < 0 || selected_light() == l; }

// Direct illumination from one sample y of light l: albedo/π · L_e · cosθ · cosθ' / r² · A.
vec3 direct_light(int l, vec3 p, vec3 n, vec3 albedo, vec3 y) {
    vec3 to_light = y - p;
    float r2 = dot(to_light, to_light);
    float r = sqrt(r2);
    vec3 w = to_light / r;
    float cos_surface = max(dot(n, w), 0.0);
    float cos_light = max(-dot(scene.lights[l].normal.xyz, w), 0.0);
    return albedo / kPi * scene.lights[l].radiance.rgb * (cos_surface * cos_light / r2 * scene.lights[l].normal.w);
}

int light_splitting(int l) { return int(scene.lights[l].edge_u.w) * int(scene.lights[l].edge_v.w); }

// Light sample j of the k = k_u · k_v stratified samples (splitting) of light l at (t2, t3):
// stratum (j mod k_u, j div k_u) of the light's k_u x k_v grid, at the same offset in each.
vec3 light_point_of(int l, vec2 u, int j) {
    int ku = int(scene.lights[l].edge_u.w);
    float kv = scene.lights[l].edge_v.w;
    vec2 s = vec2((float(j % ku) + u.x) / float(ku), (float(j / ku) + u.y) / kv);
    return scene.lights[l].corner.xyz + s.x * scene.lights[l].edge_u.xyz + s.y * scene.lights[l].edge_v.xyz;
}

// The unnormalized pinhole view ray direction (forward component 1) through film point `film`
// (pixel units) of the W x H camera.
vec3 film_ray(vec2 film) {
    vec2 ndc = 2.0 * film / vec2(camera_size()) - 1.0;
    return scene.forward.xyz + ndc.x * scene.right.w * scene.right.xyz - ndc.y * scene.up.w * scene.up.xyz;
}

vec3 film_direction(vec2 film) { return normalize(film_ray(film)); }

// Shirley and Chiu's concentric mapping of [0,1)^2 onto the unit disk (raster passes do the
// same on the host, in double: concentric_disk in raster/vulkan_renderer.cpp).
vec2 concentric_disk(vec2 u) {
    vec2 a = 2.0 * u - 1.0;
    if (a.x == 0.0 && a.y == 0.0) return vec2(0.0);
    float r, phi;
    if (abs(a.x) > abs(a.y)) {
        r = a.x;
        phi = (kPi / 4.0) * (a.y / a.x);
    } else {
        r = a.y;
        phi = kPi / 2.0 - (kPi / 4.0) * (a.x / a.y);
    }
    return r * vec2(cos(phi), sin(phi));
}

// The pose of animated object k at time tau (the one definition on the GPU; the host's is
// pose_at / apply_pose in raster/vulkan_renderer.cpp): x -> t + m x, normals n -> normalize(nm n)
// with m = R · diag(s), nm = R · diag(1 / s), R the rotation by deg degrees about the axis
// (Rodrigues), and t, deg, s interpolated as a + (b - a) · tau.
void object_pose(int k, float tau, out mat3 m, out mat3 nm, out vec3 t) {
    Object o = scene.objects[k];
    t = o.translate_open.xyz + (o.translate_close.xyz - o.translate_open.xyz) * tau;
    float deg = o.translate_open.w + (o.translate_close.w - o.translate_open.w) * tau;
    vec3 s = o.scale_open.xyz + (o.scale_close.xyz - o.scale_open.xyz) * tau;
    float theta = deg * (kPi / 180.0);
    float c = cos(theta), sn = sin(theta), ic = 1.0 - c;
    vec3 a = o.axis.xyz;
    // Columns of R (GLSL matrices are column-major).
    mat3 r = mat3(c + ic * a.x * a.x, ic * a.x * a.y + sn * a.z, ic * a.x * a.z - sn * a.y,
                  ic * a.y * a.x - sn * a.z, c + ic * a.y * a.y, ic * a.y * a.z + sn * a.x,
                  ic * a.z * a.x + sn * a.y, ic * a.z * a.y - sn * a.x, c + ic * a.z * a.z);
    m = mat3(r[0] * s.x, r[1] * s.y, r[2] * s.z);
    nm = mat3(r[0] / s.x, r[1] / s.y, r[2] / s.z);
}

// Texel (x, y) of texture tex, indices already wrapped into the texture.
vec3 texel_of(ivec4 d, int x, int y) {
    int i = d.x + 3 * (y * d.y + x);
    return vec3(texels[i], texels[i + 1], texels[i + 2]);
}

// Bilinear, repeating lookup: (u, v) is at texel coordinates (u·W, (1 − v)·H), texel (i, j)
// centred at (i + 1/2, j + 1/2), row 0 the top row.
vec3 texture_albedo(int tex, vec2 uv) {
    ivec4 d = scene.textures[tex];
    vec2 size = vec2(d.yz);
    vec2 s = vec2(uv.x, 1.0 - uv.y) * size - 0.5;
    s -= size * floor(s / size);  // into [0, size)
    vec2 f0 = min(floor(s), size - 1.0);
    vec2 f = s - f0;
    int x0 = int(f0.x), y0 = int(f0.y);
    int x1 = x0 + 1 == d.y ? 0 : x0 + 1;
    int y1 = y0 + 1 == d.z ? 0 : y0 + 1;
    vec3 top = mix(texel_of(d, x0, y0), texel_of(d, x1, y0), f.x);
    vec3 bottom = mix(texel_of(d, x0, y1), texel_of(d, x1, y1), f.x);
    return mix(top, bottom, f.y);
}

// The reflectance at a surface point: the albedo times the texture when textured.
vec3 surface_albedo(vec3 albedo, int tex, vec2 uv) {
    if (tex < 0) return albedo;
    return albedo * texture_albedo(tex, uv);
}

// Index of a target pixel inside the rendered region (region_origin(), region_width() wide): the
// per-pass mask and per-pixel t entries are per region pixel.
int region_index(ivec2 target_pixel) { return (target_pixel.y - region_origin().y) * region_width() + (target_pixel.x - region_origin().x); }

bool masked_out(ivec2 target_pixel) {
    if (!pass_has(HAB_FLAG_MASK)) return false;
    return pixel_mask[region_index(target_pixel)] == 0u;
}

// The film point of a target pixel: padded pixel target_pixel · stride plus the offset t.
vec2 film_point(ivec2 target_pixel, vec2 t) { return vec2(target_pixel * film_stride()) + t; }

// The view ray through film point `film` from `origin` (the eye, or a point on the lens: then
// through the pinhole ray's point on the focus plane). The same arithmetic in the raster and
// the ray-cast pass, and independent of the target the pixel is rendered in.
vec3 view_direction(vec2 film, vec3 origin) {
    if (scene.lens.x > 0.0) {
        vec3 focus = scene.eye.xyz + scene.lens.y * film_ray(film);
        return normalize(focus - origin);
    }
    return film_direction(film);
}

// Möller–Trumbore without the inside tests: the ray parameter of the triangle's plane and the
// barycentrics (b1, b2) of corners 1 and 2; false when the ray is (nearly) parallel to it.
bool ray_plane_of_triangle(vec3 o, vec3 d, vec3 p0, vec3 p1, vec3 p2, out float t, out vec2 bary) {
    vec3 e1 = p1 - p0;
    vec3 e2 = p2 - p0;
    vec3 pv = cross(d, e2);
    float det = dot(e1, pv);
    t = 0.0;
    bary = vec2(0.0);
    if (abs(det) < 1e-12) return false;
    float inv = 1.0 / det;
    vec3 tv = o - p0;
    vec3 qv = cross(tv, e1);
    bary = vec2(dot(tv, pv) * inv, dot(d, qv) * inv);
    t = dot(e2, qv) * inv;
    return true;
}

#endif

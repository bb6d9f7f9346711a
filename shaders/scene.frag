#version 460
// Raster pass: direct illumination of the visible surface from this pass's light samples (k
// per light with splitting, summed over the lights), each with visibility from the shadow cube
// rendered from it. The rasterizer only says which triangle the pixel sees: the surface point
// (and its texture coordinates) is where the pixel's own view ray meets that triangle's plane,
// computed from the film point (padded pixel + t_i[0..1]) and the pass's eye, never from
// interpolated attributes. So a pixel's value is the same bits in a whole-level pass and in any
// pixel-list pass (the same rasterization, scissored), and in a pass of another level too
// unless the rasterizations of the two targets give it another triangle (at an edge).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(set = 0, binding = 2) uniform sampler2DArray shadow_map;

layout(location = 0) in vec3 in_position;
layout(location = 1) flat in vec3 in_normal;
layout(location = 2) flat in vec4 in_albedo;
layout(location = 3) in vec2 in_uv;
layout(location = 4) flat in ivec2 in_info;
layout(location = 5) flat in vec3 in_corner0;
layout(location = 6) flat in vec3 in_corner1;
layout(location = 7) flat in vec3 in_corner2;
layout(location = 8) flat in vec4 in_uv01;
layout(location = 9) flat in vec2 in_uv2;
layout(location = 0) out vec4 out_radiance_depth;  // rgb radiance, a = view depth

float light_visibility(vec3 p, vec3 n, vec3 y, int layer) {
    vec3 d = p - y;
    int face = shadow_face_of(d);
    vec4 clip = shadow_face_clip(face, d);
    vec2 uv = 0.5 * clip.xy / clip.w + 0.5;
    int res = int(scene.shadow.w);
    ivec2 tap = clamp(ivec2(floor(uv * scene.shadow.w)), ivec2(0), ivec2(res - 1)) +
                res * ivec2(face % HAB_SHADOW_TILES_X, face / HAB_SHADOW_TILES_X);
    float stored = texelFetch(shadow_map, ivec3(tap, layer), 0).r;
    // The occluder's distance along the face's axis (stored depth near / w, 0: none).
    float occluder_w = scene.shadow.x / max(stored, 1e-30);
    float r = length(d);
    // Slope-scaled bias: a texel spans about 2 r / (resolution · w/r) along the receiver; scale
    // by the receiver's slope towards the light; compared along the axis (w = r · clip.w / r).
    float cos_surface = max(dot(n, -d / r), 0.05);
    float texel = 2.0 * r / scene.shadow.w * (r / clip.w);
    float bias = scene.shadow.z * texel / cos_surface + 1e-4 * r;
    return clip.w <= occluder_w + bias * (clip.w / r) ? 1.0 : 0.0;
}

void main() {
    ivec2 target_pixel = ivec2(gl_FragCoord.xy);
    if (masked_out(target_pixel)) discard;
    vec3 p = in_position;
    vec2 uv = in_uv;
    {
        vec3 o = pc.eye.xyz;
        vec3 d = view_direction(film_point(target_pixel, vec2(pc.pass_sample.w, pc.eye.w)), o);
        float t_hit;
        vec2 bary;
        // (Parallel to the ray, or behind the eye: only a degenerate sliver; keep the interpolants.)
        if (ray_plane_of_triangle(o, d, in_corner0, in_corner1, in_corner2, t_hit, bary) && t_hit > 0.0) {
            p = o + t_hit * d;
            uv = (1.0 - bary.x - bary.y) * in_uv01.xy + bary.x * in_uv01.zw + bary.y * in_uv2;
        }
    }
    vec3 n = in_normal;
    vec3 radiance = vec3(0.0);
    vec3 to_eye = pc.eye.xyz - p;
    if (in_albedo.w > 0.5 && dot(n, to_eye) > 0.0 && light_selected(in_info.y)) {
        radiance += scene.lights[in_info.y].radiance.rgb;
    }
    if ((pc.control.y & HAB_FLAG_LIGHT) != 0 && in_albedo.w < 0.5) {
        vec3 albedo = surface_albedo(in_albedo.rgb, in_info.x, uv);
        for (int l = 0; l < scene.counts.x; ++l) {
            if (!light_selected(l)) continue;
            int k = light_splitting(l);
            int first = scene.lights[l].info.z;
            vec3 sum = vec3(0.0);
            for (int j = 0; j < k; ++j) {
                vec3 y = light_point_of(l, pc.pass_sample.xy, j);
                if (dot(n, y - p) > 0.0) sum += light_visibility(p, n, y, first + j) * direct_light(l, p, n, albedo, y);
            }
            radiance += sum / float(k);
        }
    }
    if ((pc.control.y & HAB_FLAG_DEBUG_NAN) != 0 && ((target_pixel.x + target_pixel.y) & 1) == 1) {
        radiance = vec3(uintBitsToFloat(0x7fc00000u));
    }
    out_radiance_depth = vec4(radiance, dot(p - scene.eye.xyz, scene.forward.xyz));
}

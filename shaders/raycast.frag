#version 460
// Ray-cast pass: each target pixel has its own t_i (the per-pixel stream: one sequence per
// pixel, uploaded from the host sampler), so no single projection jitter serves the pass. The
// view ray and the shadow ray are traced against the same triangle list the raster pass draws.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) out vec4 out_radiance_depth;

void main() {
    ivec2 target_pixel = ivec2(gl_FragCoord.xy);
    if (masked_out(target_pixel)) discard;
    vec4 t = pixel_t[pc.control.z + target_pixel.y * pc.target.w + target_pixel.x];
    if ((pc.control.y & HAB_FLAG_DEBUG_T) != 0) {
        out_radiance_depth = t;
        return;
    }
    vec2 film = vec2(pc.target.xy + target_pixel * pc.target.z) + t.xy;
    vec3 o = scene.eye.xyz;
    vec3 d = film_direction(film);
    float t_hit;
    int tri = trace_nearest(o, d, 0.0, 1e30, t_hit);
    vec4 result = vec4(0.0);
    if (tri >= 0) {
        vec3 p = o + t_hit * d;
        Vertex v = vertices[3 * tri];
        vec3 n = v.normal.xyz;
        vec3 radiance = vec3(0.0);
        if (v.albedo.w > 0.5 && dot(n, -d) > 0.0) radiance += scene.light_radiance.rgb;
        if ((pc.control.y & HAB_FLAG_LIGHT) != 0 && v.albedo.w < 0.5) {
            int k = light_splitting();
            vec3 sum = vec3(0.0);
            for (int j = 0; j < k; ++j) {
                vec3 y = light_point_of(t.zw, j);
                vec3 to_light = y - p;
                float r = length(to_light);
                if (dot(n, to_light) > 0.0 && !occluded(p, to_light / r, 1e-4 * r, r * (1.0 - 1e-4))) {
                    sum += direct_light(p, n, v.albedo.rgb, y);
                }
            }
            radiance += sum / float(k);
        }
        if ((pc.control.y & HAB_FLAG_DEBUG_NAN) != 0 && ((target_pixel.x + target_pixel.y) & 1) == 1) {
            radiance = vec3(uintBitsToFloat(0x7fc00000u));
        }
        result = vec4(radiance, dot(p - o, scene.forward.xyz));
    }
    out_radiance_depth = result;
}

// The raster pass's shading (scene.frag; scene_reflected.frag defines HAB_REFLECTED and also
// writes D, the reflected light without the albedo, to a second attachment).
layout(set = 0, binding = 2) uniform sampler2DArray shadow_map;

layout(location = 0) out vec4 out_radiance_depth;  // rgb radiance, a = view depth
#ifdef HAB_REFLECTED
layout(location = 1) out vec4 out_reflected;  // D of Ls = Le + albedo D (ALGORITHM.md 10), a = 0
#endif

float light_visibility(vec3 p, vec3 n, vec3 y, int layer) {
    vec3 d = p - y;
    int face = shadow_face_of(d);
    vec4 clip = shadow_face_clip(face, d);
    vec2 uv = 0.5 * clip.xy / clip.w + 0.5;
    int res = int(shadow_resolution());
    ivec2 tap = clamp(ivec2(floor(uv * shadow_resolution())), ivec2(0), ivec2(res - 1)) +
                res * ivec2(face % HAB_SHADOW_TILES_X, face / HAB_SHADOW_TILES_X);
    float stored = texelFetch(shadow_map, ivec3(tap, layer), 0).r;
    // The occluder's distance along the face's axis (stored depth near / w, 0: none).
    float occluder_w = shadow_near() / max(stored, 1e-30);
    float r = length(d);
    // Slope-scaled bias: a texel spans about 2 r / (resolution · w/r) along the receiver; scale
    // by the receiver's slope towards the light; compared along the axis (w = r · clip.w / r).
    float cos_surface = max(dot(n, -d / r), 0.05);
    float texel = 2.0 * r / shadow_resolution() * (r / clip.w);
    float bias = shadow_bias_texels() * texel / cos_surface + 1e-4 * r;
    return clip.w <= occluder_w + bias * (clip.w / r) ? 1.0 : 0.0;
}

// Light sample j of light l: its layer of the shadow atlas (the light's first sample's, plus j).
float light_point_visibility(int l, int j, vec3 p, vec3 n, vec3 y) {
    return light_visibility(p, n, y, shadow_layer_base() + scene.lights[l].info.z + j);
}

#include "direct_lighting.glsl"

void main() {
    ivec2 target_pixel = ivec2(gl_FragCoord.xy);
    // No discard here: a pixel list masks its unlisted pixels by their depth (vulkan_renderer.cpp).
    vec3 p;
    vec2 uv;
    visible_surface(target_pixel, p, uv);
    vec3 n = in_normal;
    vec3 radiance = vec3(0.0);
    vec3 reflected = vec3(0.0);
    vec3 to_eye = pc.eye.xyz - p;
    if (in_albedo.w > 0.5 && dot(n, to_eye) > 0.0 && light_selected(in_info.y)) {
        radiance += scene.lights[in_info.y].radiance.rgb;
    }
    if (pass_has(HAB_FLAG_LIGHT) && in_albedo.w < 0.5) {
        vec3 albedo = surface_albedo(in_albedo.rgb, in_info.x, uv);
        radiance += direct_lighting(p, n, albedo, pass_light_sample(), reflected);
    }
    if (pass_has(HAB_FLAG_DEBUG_NAN) && ((target_pixel.x + target_pixel.y) & 1) == 1) {
        radiance = vec3(uintBitsToFloat(0x7fc00000u));
    }
    out_radiance_depth = vec4(radiance, dot(p - scene.eye.xyz, scene.forward.xyz));
#ifdef HAB_REFLECTED
    out_reflected = vec4(reflected, 0.0);
#endif
}

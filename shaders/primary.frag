#version 460
// Primary pass (ALGORITHM.md 9): what this pass's view ray of each target pixel hits, without
// light: the unit normal on the camera's side and the depth along the view axis, the albedo
// (reflectance times texture; 0 on an emitter) and the object id, the emission towards the
// camera (a light's own triangles, when that light is selected). The surface point is scene.frag's.
#extension GL_GOOGLE_include_directive : require
#include "surface.glsl"

layout(location = 0) out vec4 out_normal_depth;   // xyz normal facing the camera, w view depth
layout(location = 1) out vec4 out_albedo_object;  // rgb albedo, w object id
layout(location = 2) out vec4 out_emission;       // rgb L_e, w = 0

void main() {
    ivec2 target_pixel = ivec2(gl_FragCoord.xy);
    // A pixel list masks its unlisted pixels by their depth (vulkan_renderer.cpp), and
    // HAB_FLAG_MASK is never set for a raster pass, so this discard is never taken. It stays:
    // without one, lavapipe (Mesa 22.3.6) leaks about 970 kB per process once a pixel list's
    // primary pass has run (LeakSanitizer, 532 allocations inside libvulkan_lvp.so).
    if (masked_out(target_pixel)) discard;
    vec3 p;
    vec2 uv;
    visible_surface(target_pixel, p, uv);
    vec3 n = in_normal;
    bool front = dot(n, pc.eye.xyz - p) > 0.0;
    bool emitter = in_albedo.w > 0.5;
    vec3 emission = vec3(0.0);
    if (emitter && front && light_selected(in_info.y)) emission = scene.lights[in_info.y].radiance.rgb;
    vec3 albedo = emitter ? vec3(0.0) : surface_albedo(in_albedo.rgb, in_info.x, uv);
    out_normal_depth = vec4(front ? n : -n, dot(p - scene.eye.xyz, scene.forward.xyz));
    out_albedo_object = vec4(albedo, float(in_info.z));
    out_emission = vec4(emission, 0.0);
}

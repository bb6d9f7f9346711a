// What scene.vert hands the fragment shaders of the raster passes (scene*.frag, primary.frag),
// and the surface point a target pixel sees: where the pixel's own view ray meets the plane of
// the triangle the rasterizer gave it (never interpolated attributes), so a pixel's value is
// the same bits in a whole-level pass and in any pixel-list pass.
#ifndef HAB_SURFACE_GLSL
#define HAB_SURFACE_GLSL

#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) flat in vec3 in_normal;
layout(location = 2) flat in vec4 in_albedo;
layout(location = 3) in vec2 in_uv;
layout(location = 4) flat in ivec4 in_info;  // texture, light of an emitter, object id, 0
layout(location = 5) flat in vec3 in_corner0;
layout(location = 6) flat in vec3 in_corner1;
layout(location = 7) flat in vec3 in_corner2;
layout(location = 8) flat in vec4 in_uv01;
layout(location = 9) flat in vec2 in_uv2;

void visible_surface(ivec2 target_pixel, out vec3 p, out vec2 uv) {
    p = in_position;
    uv = in_uv;
    vec3 o = pc.eye.xyz;
    vec3 d = view_direction(film_point(target_pixel, pass_film_offset()), o);
    float t_hit;
    vec2 bary;
    // (Parallel to the ray, or behind the eye: only a degenerate sliver; keep the interpolants.)
    if (ray_plane_of_triangle(o, d, in_corner0, in_corner1, in_corner2, t_hit, bary) && t_hit > 0.0) {
        p = o + t_hit * d;
        uv = (1.0 - bary.x - bary.y) * in_uv01.xy + bary.x * in_uv01.zw + bary.y * in_uv2;
    }
}

#endif

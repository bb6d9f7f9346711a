// Layouts shared by the C++ host (raster/vulkan_renderer.cpp) and the GLSL shaders: the one
// definition of the vertex buffer, the scene uniform block and the per-pass push constants.
// Only vec4/ivec4/mat4 members, so std140 (UBO), std430 (SSBO, push constants) and the C++
// structs below agree without padding rules.
#ifndef HAB_SHARED_LAYOUT_H
#define HAB_SHARED_LAYOUT_H

#ifdef __cplusplus
#include <cstdint>
namespace hab::gpu {
struct vec4 {
    float x, y, z, w;
};
struct ivec4 {
    int32_t x, y, z, w;
};
struct mat4 {
    float m[16];  // column-major, as GLSL
};
#endif

// One vertex of a triangle list (three consecutive vertices per triangle).
struct Vertex {
    vec4 position;  // xyz world, w = 1
    vec4 normal;    // xyz unit geometric normal of the triangle (front side), w = 0
    vec4 albedo;    // rgb diffuse reflectance, w = 1 for an emitter triangle (the area light)
};

struct SceneUniforms {
    vec4 eye;             // camera position
    vec4 right;           // unit camera right (image +x), w = tan of the half field of view in x
    vec4 up;              // unit camera up (image -y), w = tan of the half field of view in y
    vec4 forward;         // unit viewing direction, w = near clip
    vec4 light_corner;    // the quad light: corner + u * edge_u + v * edge_v, (u, v) in [0,1)^2
    vec4 light_edge_u;    // w: splitting strata along u (k_u)
    vec4 light_edge_v;    // w: splitting strata along v (k_v); k = k_u · k_v light samples per sample
    vec4 light_normal;    // unit emitting side, w = area
    vec4 light_radiance;  // L_e (rgb)
    ivec4 image;          // W, H of the unpadded camera, triangle count, occluder triangle count
    vec4 shadow;          // near, far, bias in texels, shadow map resolution
};

// Per pass: target pixel (a, b) is the view ray of film point
// (origin.x + a * stride + t0, origin.y + b * stride + t1) of the W x H camera.
struct PassConstants {
    mat4 clip_from_world;  // raster passes: the jittered projection of this target
    vec4 light_sample;     // (t_i[2], t_i[3]) of this pass (shared stream), zw unused
    ivec4 target;          // origin x, origin y, stride, target width
    ivec4 control;         // target height, HAB_FLAG_* bits, first entry in the per-pixel t buffer, shadow layer (6 j + face)
};

#define HAB_FLAG_MASK 1       // pixel list: shade only target pixels whose mask entry is non-zero
#define HAB_FLAG_LIGHT 2      // the scene has the area light
#define HAB_FLAG_DEBUG_T 4    // ray-cast pass: write t_0..t_3 of the pixel instead of radiance
#define HAB_FLAG_DEBUG_NAN 8  // NaN radiance at surfaces seen by target pixels with odd a + b (tests)

#define HAB_SHADOW_FACES 6    // per light sample: the shadow image has 6 k layers
#define HAB_MAX_SPLITTING 16

#ifdef __cplusplus
static_assert(sizeof(Vertex) == 48);
static_assert(sizeof(SceneUniforms) == 11 * 16);
static_assert(sizeof(PassConstants) == 112);
}  // namespace hab::gpu
#endif

#endif

// Layouts shared by the C++ host (raster/vulkan_renderer.cpp) and the GLSL shaders: the one
// definition of the vertex buffer, the scene uniform block and the per-pass push constants.
// Only vec4/ivec4/mat4 members (and arrays of structs of them), so std140 (UBO), std430
// (SSBO, push constants) and the C++ structs below agree without padding rules.
#ifndef HAB_SHARED_LAYOUT_H
#define HAB_SHARED_LAYOUT_H

#define HAB_SHADOW_FACES 6     // per light sample: six faces, tiles of one layer of the shadow atlas
#define HAB_SHADOW_TILES_X 3   // face f at tile (f mod 3, f div 3) of its layer
#define HAB_SHADOW_TILES_Y 2
#define HAB_MAX_SPLITTING 16   // light samples per primary sample of one light
#define HAB_MAX_LIGHTS 8       // quad area lights of a scene
#define HAB_MAX_LIGHT_SAMPLES 32  // light samples of all lights together per primary sample (shadow cubes)
#define HAB_MAX_OBJECTS 16     // animated rigid objects of a scene
#define HAB_MAX_TEXTURES 16    // textures of a scene
#define HAB_SOBOL_BITS 32      // direction numbers per Sobol' dimension (hw_model/sampler_sobol.hpp)
#define HAB_BVH_MAX_DEPTH 48   // levels below the BVH's root (raster/bvh.hpp); the ray-cast pass's stack holds 50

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
    vec4 position;  // xyz world (static) or object space (animated), w = 1
    vec4 normal;    // xyz unit geometric normal of the triangle (front side), same space, w = 0
    vec4 albedo;    // rgb diffuse reflectance, w = 1 for an emitter triangle
    vec4 uv;        // xy texture coordinates (v up), zw = 0
    ivec4 info;     // texture (-1: none), animated object (-1: static), light of an emitter, object id (§9)
};

// One quad light: corner + u * edge_u + v * edge_v, (u, v) in [0,1)^2.
struct Light {
    vec4 corner;    // w = 0
    vec4 edge_u;    // w: splitting strata along u (k_u)
    vec4 edge_v;    // w: splitting strata along v (k_v); k = k_u · k_v light samples per sample
    vec4 normal;    // unit emitting side, w = area
    vec4 radiance;  // L_e (rgb), w = 0
    ivec4 info;     // first emitter triangle, emitter triangles, first light sample (its shadow layer), k
};

// An animated rigid object: at time tau, x -> T(tau) + R(axis, deg(tau)) (S(tau) ⊙ x) with
// T, deg and S interpolated as a + (b - a) tau (object_pose in common.glsl, pose_at on the host).
struct Object {
    vec4 translate_open;   // xyz, w = degrees at the open
    vec4 translate_close;  // xyz, w = degrees at the close
    vec4 axis;             // unit rotation axis, w = 0
    vec4 scale_open;       // xyz, w = 0
    vec4 scale_close;      // xyz, w = 0
};

struct SceneUniforms {
    vec4 eye;       // camera position (the lens centre)
    vec4 right;     // unit camera right (image +x), w = tan of the half field of view in x
    vec4 up;        // unit camera up (image -y), w = tan of the half field of view in y
    vec4 forward;   // unit viewing direction, w = near clip
    vec4 lens;      // aperture radius (0: pinhole), focus distance, 0, 0
    ivec4 image;    // W, H of the unpadded camera, triangle count, occluder triangle count (non-emitters first)
    ivec4 counts;   // lights, animated objects, selected light (-1: all), per-pixel t entry stride in vec4s
    ivec4 dims;     // sample dimension of the light (first of 2), lens (first of 2), time; -1 when absent; d
    vec4 shadow;    // near (depth is near / w, no far plane), 0, bias in texels, shadow map resolution
    ivec4 bvh;      // ray-cast pass: BVH nodes (0: test every triangle), its static triangles, animated triangles after them, 0
    Light lights[HAB_MAX_LIGHTS];
    Object objects[HAB_MAX_OBJECTS];
    ivec4 textures[HAB_MAX_TEXTURES];  // first float in the texel buffer, width, height, 0
    // HAB_FLAG_DEVICE_SOBOL: [16 n + v] = the XOR of the direction numbers v_(4n+b+1) of the set
    // bits b of v, for Sobol' dimensions 0..3 (x..w; the words' bits): the generator matrices
    // times an index, one nibble of it at a time (shaders/sobol.glsl).
    ivec4 sobol_nibbles[HAB_SOBOL_BITS / 4 * 16];
};

// A ray-cast pass renders a batch of samples at once, sample first + k as tile k of its
// rendering (row-major, `tiles per row` to a row, each tile the region's size), so that a
// small region still fills several of the rasterizer's bins (lavapipe: 64x64, one thread each).
// Per pass: target pixel (a, b) of a lattice level's target is the view ray of film point
// (a * stride + t0, b * stride + t1) of the W x H camera. The pass renders the region
// (region x, region y) + [0, region width) x [0, region height) of it: the whole target for a
// lattice level, the bounding box of a pixel list (of the level-m target) otherwise; the
// projection never depends on the region.
struct PassConstants {
    mat4 clip_from_world;  // raster passes: the jittered (and, with a lens, sheared) projection of this level
    vec4 pass_sample;      // raster passes: light sample (t_i[2], t_i[3]), time tau, t0 (= t_i[0]);
                           // ray-cast passes: tiles per row, tiles (the batch's samples), 0, 0
    vec4 eye;              // raster passes: this pass's point on the lens (the eye without a lens), w = t1 (= t_i[1])
    ivec4 target;          // region x, region y, stride, region width; shadow passes: light, light sample, face, 0
    ivec4 control;         // region height, HAB_FLAG_* bits, the pass's layer of its rendering (raster
                           // passes; else 0), and: the layer rendered (shadow passes),
                           // the layer of the pass's first light sample (raster passes), or the first
                           // tile's sample index i (ray-cast passes, the word's bits)
};

#define HAB_FLAG_MASK 1       // ray-cast pixel list: shade only region pixels whose mask entry is non-zero
#define HAB_FLAG_LIGHT 2      // the scene has at least one area light
#define HAB_FLAG_DEBUG_T 4    // ray-cast pass: write t_0..t_3 of the pixel instead of radiance
#define HAB_FLAG_DEBUG_NAN 8  // NaN radiance at surfaces seen by target pixels with odd a + b (tests)
#define HAB_FLAG_TEXTURES 16  // the scene has textures
#define HAB_FLAG_MOTION 32    // the scene has animated objects
#define HAB_FLAG_BRUTE_FORCE 64  // ray-cast pass: test every triangle instead of traversing the BVH (tests)
#define HAB_FLAG_DEVICE_SOBOL 128  // ray-cast pass: the per-pixel t buffer holds each pixel's Sobol' seed words
                                   // (hw_model/sampler_sobol.hpp), the shader computes t_i (shaders/sobol.glsl)
#define HAB_FLAG_DEBUG_T_HIGH 256  // with HAB_FLAG_DEBUG_T: write t_4..t_7 (0 beyond d) instead (tests)

#ifdef __cplusplus
static_assert(sizeof(Vertex) == 80);
static_assert(sizeof(Light) == 96);
static_assert(sizeof(Object) == 80);
static_assert(sizeof(SceneUniforms) ==
              10 * 16 + HAB_MAX_LIGHTS * 96 + HAB_MAX_OBJECTS * 80 + HAB_MAX_TEXTURES * 16 + HAB_SOBOL_BITS * 4 * 16);
static_assert(sizeof(SceneUniforms) <= 16384);  // maxUniformBufferRange is at least 16 KiB
static_assert(sizeof(PassConstants) == 128);     // maxPushConstantsSize is at least 128 bytes
static_assert(HAB_MAX_LIGHT_SAMPLES <= 256);  // shadow layers: maxImageArrayLayers is at least 256
}  // namespace hab::gpu
#endif

#endif

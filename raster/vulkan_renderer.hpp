#pragma once
// The Vulkan renderer behind the renderer interface (hw_model/renderer.hpp).
//
// Shared stream: sample i over a lattice level is one raster pass of the level's size, its
// projection jittered so that target pixel (a, b) is exactly the view ray of film point
// ((a, b)·stride + (t_i[0], t_i[1])) of the unpadded W x H camera (the padding widens the
// frustum). A pixel list is a part of the full-resolution (level m) pass: the same target,
// projection, viewport and pass constants (lens point, time, light samples), the render area
// and scissor its bounding box (only that is cleared, shaded and read back) and a depth mask
// over the box (unlisted pixels start at depth 0, so no fragment of theirs passes the depth test
// and none is shaded; only listed pixels are work). So pixel-list passes are bit-identical to
// whole-level passes: a listed pixel has the
// very rasterization and arithmetic of the whole pass, whatever the list. The rasterization
// only picks the triangle a pixel sees; the fragment shader takes the surface point (and uv)
// where the pixel's own view ray meets that triangle's plane, so a lattice-level pass gives the
// full-resolution pass's bits too, except where its other rasterization (another target size)
// gives a sample on an edge another triangle. Visibility of the light sample (t_i[2], t_i[3])
// comes from a shadow cube rendered from that light point in the same submission.
//
// Per-pixel stream: every pixel has its own t_i, which no projection jitter can give a whole
// pass, so those passes are ray-cast passes: a full-target triangle whose fragment shader reads
// the pixel's t_i (uploaded from the host sampler) and traces the view ray and the shadow ray
// against the same triangle list the raster pass draws.
//
// Effects, each only when the scene needs it (sample_layout): a thin lens moves the eye of a
// raster pass to its lens sample on the aperture disk and shears the projection so that the
// focus plane stays fixed; animated objects take the pass's time tau in the vertex shaders
// (scene and shadow passes alike); textures multiply the albedo (bilinear lookups in a texel
// buffer, the same function in both passes); several lights each get k shadow cubes per pass
// and their contributions are summed. The ray-cast pass does the same per pixel with the
// pixel's own lens and time samples.
//
// Passes go out in a ring of submissions (several samples each, one fence each); the results
// of one are read back from persistently mapped buffers while the next ones render. A
// submission's raster passes are layers of one rendering, and their shadow cubes layers of
// another (batch_renderings; the same bits as one rendering each). NaN/Inf
// radiance is replaced by 0 and counted (stats().nonfinite_samples).
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "hw_model/renderer.hpp"
#include "hw_model/sampler.hpp"
#include "raster/bvh.hpp"
#include "raster/vulkan_context.hpp"
#include "raster/vulkan_scene.hpp"

namespace hab {

struct VulkanRendererOptions {
    VulkanContextOptions context;
    uint32_t shadow_resolution = 512;         // texels per side of each shadow cube face
    // Coarse lattice levels' cubes: a level of stride s (padded pixels per target pixel) gets
    // faces of max(coarse_shadow_resolution, ceil(shadow_resolution / s)) texels, so a face
    // texel keeps spanning about what a pixel of that level does; pixel lists and the
    // full-resolution level keep shadow_resolution. 0: every pass shadow_resolution.
    uint32_t coarse_shadow_resolution = 0;
    uint32_t ring_size = 3;                   // submissions in flight
    uint32_t max_samples_per_submission = 16;
    // A submission's target passes in groups, each group's passes as layers of one rendering and
    // their shadow cubes as layers of another (the same bits); false: one rendering per pass and
    // per pass's cubes (benchmarks, tests).
    bool batch_renderings = true;
    // A group's shadow cubes take at most this many bytes (one pass's at least): on lavapipe a
    // group whose cubes leave the CPU's L2 cache is slower than one rendering per pass
    // (bench_vulkan: 16 cubes of 64^2 faces, 1.5 MiB, 0.27 against 0.34 ms a pass at level 0;
    // of 128^2, 6 MiB, 1.71 against 1.17 ms). A GPU would take larger groups.
    uint64_t shadow_group_bytes = uint64_t{2} << 20;
    // A raster pass over a pixel list reads back only the readback_tile x readback_tile tiles
    // that hold listed pixels (the same bits; lavapipe copies an image texel by texel, about
    // 1 ms a pass for the 2 MiB of a demodulated 256x256 region). 0: the whole bounding box.
    uint32_t readback_tile = 8;
    bool raycast_shared_stream = false;  // shared stream through the ray-cast pass too (tests)
    bool raycast_brute_force = false;    // ray-cast pass: every triangle per ray instead of the BVH (tests)
    // Ray-cast pass with the Sobol sampler: each pixel's t_i computed in the shader from its seed
    // words (hw_model/sampler_sobol.hpp), the same bits as the host's; false: uploaded per
    // sample from the host sampler, as for the other samplers (tests, bench_raycast).
    bool device_sobol = true;
    BvhBuildOptions bvh;  // the ray-cast pass's BVH (its shape only: the hits are the same)
    uint32_t debug_flags = 0;            // HAB_FLAG_DEBUG_T / HAB_FLAG_DEBUG_NAN (tests)
    int light = -1;  // shade(): -1 all lights; j: only light j's integral (its emitters seen directly too)
};

struct VulkanRenderStats {
    uint64_t passes = 0;          // target passes (one per sample and request)
    uint64_t primary_passes = 0;  // of them, primary passes (ALGORITHM.md §9: no light)
    uint64_t shadow_passes = 0;   // shadow cubes rendered
    uint64_t shadow_renderings = 0;  // renderings they took (a submission's cubes share one, layered)
    std::map<uint32_t, uint64_t> shadow_passes_per_resolution;  // the same per face resolution (texels a side)
    std::vector<uint64_t> shadow_passes_per_light;  // the same per light of the scene
    uint64_t shadow_atlas_bytes = 0;  // the shadow maps' texels (the cubes of one group of passes)
    uint64_t submissions = 0;
    uint64_t target_renderings = 0;  // renderings the raster passes took (a submission's passes share one)
    uint64_t target_image_bytes = 0;      // the target attachments' texels now (colour and depth, every layer)
    uint64_t max_target_image_bytes = 0;  // and at most so far
    uint64_t shaded_samples = 0;  // requested pixels x samples: the work
    uint64_t nonfinite_samples = 0;  // samples whose radiance or depth was NaN/Inf, replaced by 0
};

class VulkanRenderer : public Renderer {
public:
    // The sampler must have the scene's sample_dimensions. Throws std::runtime_error when no
    // Vulkan device can run it, or a shader or an allocation fails.
    VulkanRenderer(TriangleScene scene, std::shared_ptr<const Sampler> sampler, VulkanRendererOptions options = {});
    ~VulkanRenderer() override;
    VulkanRenderer(const VulkanRenderer&) = delete;
    VulkanRenderer& operator=(const VulkanRenderer&) = delete;

    const SceneInfo& scene() const override;
    // All lights, or only options.light.
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override;
    // Only light `light`'s contribution (-1: all lights): its direct illumination and its own
    // emitters seen directly. The sum over the lights of these is shade()'s image.
    void shade_light(int light, const Lattice& lattice, const ShadeRequest& request, ShadeResult& out);
    // Primary passes (ALGORITHM.md §9): one raster pass per sample without light; the emission
    // is that of all lights, or of light `light` alone (its own emitters).
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override;
    void primary_light(int light, const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out);
    int light_count() const;

    const VulkanRenderStats& stats() const;
    uint32_t shadow_resolution() const;  // texels per side of a shadow cube face (the full-resolution level's)
    // Texels per side of the faces of a pass over a target of `stride` padded pixels per pixel.
    uint32_t shadow_resolution_of_stride(int stride) const;
    const VulkanContext& context() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// A view of one light of a VulkanRenderer as a Renderer of its own (ALGORITHM.md §7: each
// area light is its own integral with its own hierarchy). The renderer must outlive it.
class VulkanLightRenderer : public Renderer {
public:
    VulkanLightRenderer(VulkanRenderer& renderer, int light);
    const SceneInfo& scene() const override { return renderer_.scene(); }
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override {
        renderer_.shade_light(light_, lattice, request, out);
    }
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override {
        renderer_.primary_light(light_, lattice, request, out);
    }
    int light() const { return light_; }

private:
    VulkanRenderer& renderer_;
    int light_;
};

// The pose of an animated object at time tau (the host's definition; object_pose in
// shaders/common.glsl is the GPU's, and tests/test_vulkan_effects.cpp checks they agree):
// translate, degrees and scale interpolated as a + (b - a) · tau, the open pose's axis.
RigidPose pose_at(const AnimatedTransform& motion, double tau);
// x -> translate + R(axis, degrees) · (scale ⊙ x)
Vec3f apply_pose(const RigidPose& pose, const Vec3f& x);
// A normal under the pose: normalize(R · (n / scale)).
Vec3f apply_pose_to_normal(const RigidPose& pose, const Vec3f& n);

}  // namespace hab

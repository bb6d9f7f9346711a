#pragma once
// The Vulkan renderer behind the renderer interface (hw_model/renderer.hpp).
//
// Shared stream: sample i over a target (a lattice level, or the bounding box of a pixel list)
// is one raster pass of the target's size, its projection jittered so that target pixel (a, b)
// is exactly the view ray of film point (origin + (a, b)·stride + (t_i[0], t_i[1])) of the
// unpadded W x H camera (the padding widens the frustum). A pixel list shades only its pixels
// (a mask buffer; the other fragments are discarded first). Visibility of the light sample
// (t_i[2], t_i[3]) comes from a shadow cube rendered from that light point in the same
// submission.
//
// Per-pixel stream: every pixel has its own t_i, which no projection jitter can give a whole
// pass, so those passes are ray-cast passes: a full-target triangle whose fragment shader reads
// the pixel's t_i (uploaded from the host sampler) and traces the view ray and the shadow ray
// against the same triangle list the raster pass draws.
//
// Passes go out in a ring of submissions (several samples each, one fence each); the results
// of one are read back from persistently mapped buffers while the next ones render. NaN/Inf
// radiance is replaced by 0 and counted (stats().nonfinite_samples).
#include <cstdint>
#include <memory>

#include "hw_model/renderer.hpp"
#include "hw_model/sampler.hpp"
#include "raster/vulkan_context.hpp"
#include "raster/vulkan_scene.hpp"

namespace hab {

struct VulkanRendererOptions {
    VulkanContextOptions context;
    uint32_t shadow_resolution = 512;         // texels per side of each shadow cube face
    uint32_t ring_size = 3;                   // submissions in flight
    uint32_t max_samples_per_submission = 16;
    bool raycast_shared_stream = false;  // shared stream through the ray-cast pass too (tests)
    uint32_t debug_flags = 0;            // HAB_FLAG_DEBUG_T / HAB_FLAG_DEBUG_NAN (tests)
};

struct VulkanRenderStats {
    uint64_t passes = 0;          // target passes (one per sample and request)
    uint64_t shadow_passes = 0;   // shadow cubes rendered
    uint64_t submissions = 0;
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
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override;

    const VulkanRenderStats& stats() const;
    const VulkanContext& context() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace hab

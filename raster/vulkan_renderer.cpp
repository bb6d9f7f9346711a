#include "raster/vulkan_renderer.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "hw_model/golden_model.hpp"
#include "hw_model/sampler_sobol.hpp"
#include "raster/bvh.hpp"
#include "raster/host_math.hpp"
#include "raster/vulkan_camera.hpp"
#include "raster/vulkan_scene_checks.hpp"
#include "raster/vulkan_pipeline.hpp"
#include "raster/vulkan_readback.hpp"
#include "shaders/shared_layout.h"

namespace hab {

namespace {

constexpr VkFormat kColorFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
constexpr VkDeviceSize kMaxReadbackBytes = VkDeviceSize{32} << 20;  // per ring slot
// A submission's layered target attachments together stay within this (one layer at least), and
// an attachment is grown to cover earlier needs too only while it does.
constexpr uint64_t kMaxTargetLayerBytes = uint64_t{128} << 20;
constexpr float kShadowNear = 1e-3f;
// The shadow atlas holds the cubes of one group of passes (passes_per_rendering), within this
// many bytes at the full face size (at least one sample's, which may be more: init refuses only
// beyond half the machine's memory).
constexpr uint64_t kShadowAtlasBudget = uint64_t{256} << 20;

gpu::vec4 vec4_of(const Vec3f& v, double w) {
    return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]), static_cast<float>(w)};
}

void memory_barrier(VkCommandBuffer cmd, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                    VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access) {
    VkMemoryBarrier2 b{};
    b.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER_2;
    b.srcStageMask = src_stage;
    b.srcAccessMask = src_access;
    b.dstStageMask = dst_stage;
    b.dstAccessMask = dst_access;
    VkDependencyInfo dep{};
    dep.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO;
    dep.memoryBarrierCount = 1;
    dep.pMemoryBarriers = &b;
    vkCmdPipelineBarrier2(cmd, &dep);
}

// A colour attachment of a rendering and the value it is cleared to.
struct ColorAttachment {
    VkImageView view = VK_NULL_HANDLE;
    VkClearColorValue clear{};
};

// How a rendering starts its depth attachment: cleared to a value, or loaded (a pixel list's
// depth mask, written by a copy just before).
enum class DepthStart { clear, load };

// Begins dynamic rendering into the colour attachments (cleared, kept; none for a depth-only
// pass) and one depth attachment (cleared to `depth_clear` or loaded, kept only when
// `keep_depth`) over `region`, with the viewport covering `extent` (the whole target: it fixes
// the window coordinates, hence the rasterization) and the scissor `region` (fragments outside
// it are never shaded).
void begin_rendering(VkCommandBuffer cmd, std::span<const ColorAttachment> colors, VkImageView depth_view,
                     VkExtent2D extent, VkRect2D region, float depth_clear = 1.0f, bool keep_depth = false,
                     DepthStart depth_start = DepthStart::clear, uint32_t layers = 1) {
    std::array<VkRenderingAttachmentInfo, 4> color_atts{};
    for (size_t k = 0; k < colors.size(); ++k) {
        VkRenderingAttachmentInfo& a = color_atts[k];
        a.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
        a.imageView = colors[k].view;
        a.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        a.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        a.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        a.clearValue.color = colors[k].clear;
    }
    VkRenderingAttachmentInfo depth_att{};
    depth_att.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
    depth_att.imageView = depth_view;
    depth_att.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
    depth_att.loadOp = depth_start == DepthStart::load ? VK_ATTACHMENT_LOAD_OP_LOAD : VK_ATTACHMENT_LOAD_OP_CLEAR;
    depth_att.storeOp = keep_depth ? VK_ATTACHMENT_STORE_OP_STORE : VK_ATTACHMENT_STORE_OP_DONT_CARE;
    depth_att.clearValue.depthStencil = {depth_clear, 0};
    VkRenderingInfo rendering{};
    rendering.sType = VK_STRUCTURE_TYPE_RENDERING_INFO;
    rendering.renderArea = region;
    rendering.layerCount = layers;
    rendering.colorAttachmentCount = static_cast<uint32_t>(colors.size());
    rendering.pColorAttachments = colors.empty() ? nullptr : color_atts.data();
    rendering.pDepthAttachment = &depth_att;
    vkCmdBeginRendering(cmd, &rendering);
    const VkViewport viewport{0, 0, static_cast<float>(extent.width), static_cast<float>(extent.height), 0, 1};
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &region);
}

// Ray-cast passes: tiles per row of a rendering of `samples` samples, near square so that
// neither side of the rendering outgrows the other.
uint32_t raycast_tiles_per_row(uint32_t samples) {
    uint32_t tiles_x = 1;
    while (tiles_x * tiles_x < samples) ++tiles_x;
    return tiles_x;
}

// The extent of a ray-cast rendering of `samples` samples of a region.
VkExtent2D raycast_tiled_extent(uint32_t samples, uint32_t region_width, uint32_t region_height) {
    const uint32_t tiles_x = raycast_tiles_per_row(samples);
    return {tiles_x * region_width, (samples + tiles_x - 1) / tiles_x * region_height};
}

// SceneUniforms::sobol_nibbles: [16 n + v] the XOR of the direction numbers of the set bits of
// nibble n of an index equal to v, for the four Sobol' dimensions.
static_assert(HAB_SOBOL_BITS == kSobolBits && kSobolDimensions == 4);  // x..w of an ivec4
std::array<gpu::ivec4, HAB_SOBOL_BITS / 4 * 16> sobol_nibble_table() {
    std::array<gpu::ivec4, HAB_SOBOL_BITS / 4 * 16> table{};
    const SobolDirections& v = sobol_directions();
    for (int n = 0; n < kSobolBits / 4; ++n) {
        for (uint32_t nibble = 0; nibble < 16; ++nibble) {
            std::array<uint32_t, kSobolDimensions> x{};
            for (int b = 0; b < 4; ++b) {
                if ((nibble >> b) & 1u) {
                    for (size_t d = 0; d < x.size(); ++d) x[d] ^= v[d][static_cast<size_t>(4 * n + b)];
                }
            }
            table[static_cast<size_t>(16 * n) + nibble] = {std::bit_cast<int32_t>(x[0]), std::bit_cast<int32_t>(x[1]),
                                                          std::bit_cast<int32_t>(x[2]), std::bit_cast<int32_t>(x[3])};
        }
    }
    return table;
}

// What a target pass computes, and into how many colour attachments (RGBA32F each, read back
// one after the other per pass).
enum class PassKind {
    shade,            // (Ls, depth)
    shade_reflected,  // (Ls, depth), (D, 0): ALGORITHM.md §10
    primary,          // (normal, depth), (albedo, object), (emission, 0): ALGORITHM.md §9
};

uint32_t attachments_of(PassKind kind) {
    switch (kind) {
        case PassKind::shade: return 1;
        case PassKind::shade_reflected: return 2;
        case PassKind::primary: return 3;
    }
    return 1;
}

uint32_t total_light_samples_of(const TriangleScene& scene) {
    uint32_t k = 0;
    for (const QuadLight& light : scene.lights) k += static_cast<uint32_t>(light.splitting());
    return k;
}

}  // namespace

struct VulkanRenderer::Impl {
    TriangleScene scene;
    std::shared_ptr<const Sampler> sampler;
    VulkanRendererOptions options;
    VulkanRenderStats stats;
    uint32_t vertex_count = 0;
    uint32_t occluder_vertex_count = 0;
    FilmTangents tan;  // set per lattice (they depend on W / H)
    SampleLayout layout;
    struct LightRange {
        uint32_t first_triangle = 0, triangles = 0;  // its emitter triangles (after the occluders)
        uint32_t first_sample = 0;                   // its first light sample: shadow layers 6 first ...
        uint32_t faces = 0;                          // shadow_faces_in_front of its normal
    };
    std::vector<LightRange> light_ranges;
    uint32_t total_light_samples = 0;  // all lights' k together
    uint32_t pass_shadow_resolution = 0;  // the current request's faces (shadow_resolution_of_stride)
    // Samples whose cubes the atlas holds at once, those of one group of a submission's passes
    // (passes_per_rendering): sample b of a group has its light samples in layers
    // b · K + (light's first sample) + j, K = total_light_samples (record).
    uint32_t shadow_batch = 1;
    uint32_t t_stride = 1;             // vec4s per entry of the per-pixel t buffer
    bool device_sobol = false;         // HAB_FLAG_DEVICE_SOBOL: the buffer holds seed words per pixel instead
    uint32_t seed_stride = 1;          // then vec4s of seed words per target pixel
    uint64_t requests = 0;             // ray-cast requests so far (which one a slot's seed words are of)
    std::array<gpu::ivec4, HAB_SOBOL_BITS / 4 * 16> sobol_nibbles{};  // SceneUniforms::sobol_nibbles

    std::unique_ptr<VulkanContext> ctx;  // first member with Vulkan objects: destroyed last
    VulkanBuffer vertices;
    VulkanBuffer uniforms;
    VulkanBuffer mask;
    // A pixel list's raster passes start from this depth over the region: 1 (the clear value)
    // at listed pixels, 0 elsewhere, so that no fragment of an unlisted pixel passes the depth
    // test (LESS) and the rasterizer skips its shading (on lavapipe, a discard in the shader
    // does not: the masked lanes run the whole shader). Listed pixels see exactly the cleared
    // depth of a whole-level pass, hence the same bits.
    VulkanBuffer depth_mask;
    VulkanBuffer texels;  // rgb floats of every texture, one after the other (a dummy when none)
    // The ray-cast pass's BVH over the static triangles (raster/bvh.hpp; dummies when empty).
    VulkanBuffer bvh_nodes;      // two vec4s per node
    VulkanBuffer bvh_triangles;  // three vec4s per entry: the BVH's triangles, then the animated ones
    gpu::ivec4 bvh_counts{};     // SceneUniforms::bvh
    VkBufferView bvh_node_view = VK_NULL_HANDLE;
    VkBufferView bvh_triangle_view = VK_NULL_HANDLE;
    VkBufferView vertex_view = VK_NULL_HANDLE;  // the vertex buffer as texels (raycast.frag)
    VulkanImage color, depth, shadow_depth;  // shadow_depth: the cube faces, sampled by scene.frag
    std::array<VulkanImage, 2> extra_color;  // attachments 1 and 2 (D; a primary pass's albedo and emission)
    VkSampler shadow_sampler = VK_NULL_HANDLE;
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
    VkDescriptorPool descriptor_pool = VK_NULL_HANDLE;
    VkPipeline raster_pipeline = VK_NULL_HANDLE;
    VkPipeline raster_reflected_pipeline = VK_NULL_HANDLE;
    VkPipeline primary_pipeline = VK_NULL_HANDLE;
    VkPipeline shadow_pipeline = VK_NULL_HANDLE;
    VkPipeline raycast_pipeline = VK_NULL_HANDLE;

    struct Slot {
        VkCommandBuffer cmd = VK_NULL_HANDLE;
        VkFence fence = VK_NULL_HANDLE;
        VkDescriptorSet set = VK_NULL_HANDLE;
        VulkanBuffer readback;   // RGBA32F per target pixel and sample of the batch
        VulkanBuffer pixel_t;    // vec4 t per target pixel and sample (ray-cast passes), or seed words per pixel
        uint64_t seeds_of_request = 0;  // device_sobol: the request whose seed words pixel_t holds (0: none)
        VkBufferView pixel_t_view = VK_NULL_HANDLE;  // it as texels
        bool in_flight = false;
        uint32_t first = 0, count = 0;
    };
    std::vector<Slot> slots;
    size_t next_slot = 0;

    Impl(TriangleScene s, std::shared_ptr<const Sampler> smp, VulkanRendererOptions o)
        : scene(std::move(s)), sampler(std::move(smp)), options(o) {}

    ~Impl() {
        if (!ctx) return;
        const VkDevice d = ctx->device();
        vkDeviceWaitIdle(d);
        for (Slot& slot : slots) {
            if (slot.fence != VK_NULL_HANDLE) vkDestroyFence(d, slot.fence, nullptr);
            if (slot.cmd != VK_NULL_HANDLE) vkFreeCommandBuffers(d, ctx->command_pool(), 1, &slot.cmd);
            slot.readback.reset();
            if (slot.pixel_t_view != VK_NULL_HANDLE) vkDestroyBufferView(d, slot.pixel_t_view, nullptr);
            slot.pixel_t.reset();
        }
        for (VkPipeline p : {raycast_pipeline, shadow_pipeline, raster_pipeline, raster_reflected_pipeline, primary_pipeline}) {
            if (p != VK_NULL_HANDLE) vkDestroyPipeline(d, p, nullptr);
        }
        if (descriptor_pool != VK_NULL_HANDLE) vkDestroyDescriptorPool(d, descriptor_pool, nullptr);
        if (pipeline_layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(d, pipeline_layout, nullptr);
        if (set_layout != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(d, set_layout, nullptr);
        if (shadow_sampler != VK_NULL_HANDLE) vkDestroySampler(d, shadow_sampler, nullptr);
        shadow_depth.reset();
        depth.reset();
        color.reset();
        for (VulkanImage& image : extra_color) image.reset();
        mask.reset();
        depth_mask.reset();
        texels.reset();
        for (VkBufferView v : {bvh_node_view, bvh_triangle_view, vertex_view}) {
            if (v != VK_NULL_HANDLE) vkDestroyBufferView(d, v, nullptr);
        }
        bvh_nodes.reset();
        bvh_triangles.reset();
        uniforms.reset();
        vertices.reset();
    }

    bool has_light() const { return !scene.lights.empty(); }
    // Raster passes of a submission of `count` over `target` that share one rendering (and,
    // with `shadow`, one rendering of their cubes, within options.shadow_group_bytes at the
    // current request's face size), their target images within kMaxTargetLayerBytes: the
    // layers the target images need.
    uint32_t passes_per_rendering(uint32_t count, bool shadow, const Target& target, uint32_t attachments) const {
        if (!options.batch_renderings) return 1;
        uint64_t group = count;
        if (shadow) {  // within shadow_group_bytes at this request's faces, and within the atlas
            group = std::min<uint64_t>(
                {group, shadow_group_samples(pass_shadow_resolution, total_light_samples), shadow_batch});
        }
        // The images reach the region's far corner.
        const uint64_t layer_bytes = uint64_t{target.region_x + target.region_width} *
                                     (target.region_y + target.region_height) * 16 * attachments;
        group = std::min(group, kMaxTargetLayerBytes / layer_bytes);
        return static_cast<uint32_t>(std::max<uint64_t>(group, 1));
    }
    // Passes whose cubes (faces of `res` texels, `k` light samples a pass) fit in
    // options.shadow_group_bytes (at least 1).
    uint64_t shadow_group_samples(uint32_t res, uint64_t k) const {
        const uint64_t cube_bytes = uint64_t{HAB_SHADOW_FACES} * res * res * 4;
        return std::max<uint64_t>(options.shadow_group_bytes / (cube_bytes * std::max<uint64_t>(k, 1)), 1);
    }
    uint32_t rendering_group = 1;  // passes_per_rendering of the current request's submissions
    uint32_t shadow_resolution_of_stride(int stride) const {
        const uint32_t full = options.shadow_resolution, coarse = options.coarse_shadow_resolution;
        if (coarse == 0 || stride <= 1) return full;
        const auto s = static_cast<uint32_t>(stride);
        return std::max(coarse, (full + s - 1) / s);
    }
    // One layer per light sample of each of shadow_batch samples: its cube's faces side by side.
    uint32_t shadow_layers() const { return std::max<uint32_t>(total_light_samples, 1) * shadow_batch; }

    void init();
    void upload_scene();
    void create_pipelines();
    VkPipeline create_pipeline(const char* vert, const char* frag, uint32_t color_attachments, bool depth_test,
                               VkCompareOp depth_compare);
    void transition_shadow_initially();
    // `layers`: of the target images (1 for a ray-cast pass, whose batch is tiles instead).
    void ensure_capacity(const Target& target, uint32_t batch, uint32_t attachments, bool raycast, uint32_t layers);
    void update_slot_descriptors(Slot& slot);
    void upload_bvh(const std::vector<gpu::Vertex>& data);
    // A texel buffer (R32G32B32A32_SFLOAT) holding `texels_of`, and its view; refused beyond the device's limit.
    void upload_texel_buffer(const char* what, const std::vector<gpu::vec4>& texels_of, VulkanBuffer& buffer,
                             VkBufferView& view);
    void check_texel_buffer(const char* what, uint64_t texels_needed) const;
    // A view of the whole buffer as R32G32B32A32_UINT texels (the shaders bit-cast them).
    VkBufferView texel_view(const VulkanBuffer& buffer) const;
    // std::invalid_argument naming the scene, `what` and the device's limit when `amount` exceeds it.
    void check_device_limit(const char* what, uint64_t amount, uint64_t limit, const char* units) const;
    void check_storage_buffer(const char* what, uint64_t bytes) const;
    void set_camera(const Lattice& lattice, int light);
    // The shadow cubes of every pass of `passes` (pass b's in layers b · K + ...), one rendering.
    void record_shadow_cubes(VkCommandBuffer cmd, std::span<const gpu::PassConstants> passes, int light);
    void record(Slot& slot, const Lattice& lattice, const Target& target, bool raycast, PassKind kind, int light);
    // Barriers before a target rendering: the colour attachments and the depth attachment.
    // With `depth_mask` (a raster pass over a pixel list), the depth attachment's region is
    // written from it (depth_mask below) instead of being cleared by the rendering.
    void attachments_for_rendering(VkCommandBuffer cmd, std::span<const VkImage> colour_images,
                                   const Target* depth_mask = nullptr, uint32_t layers = 1);
    void record_raycast_tiles(const Slot& slot, const Target& target, int32_t flags, VkImage image,
                              const ColorAttachment& attachment);

    // Renders samples [first, end) of the target in submissions of up to `batch` passes, calling
    // decode(slot, data) for each submission's readback, in submission order.
    template <class Decode>
    void run_passes(const Lattice& lattice, const Target& target, const ShadeRequest& request, bool raycast,
                    PassKind kind, int light, Decode decode);
    void shade(int light, const Lattice& lattice, const ShadeRequest& request, ShadeResult& out);
    void primary(int light, const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out);
    const float* wait_for(Slot& slot);
};

void VulkanRenderer::Impl::init() {
    layout = sample_layout(scene);
    check_renderable_scene(scene, sampler.get(), layout, options.light);
    t_stride = layout.dimensions > 4 ? 2 : 1;
    device_sobol = options.device_sobol && sampler->is_sobol_sequence();
    seed_stride = static_cast<uint32_t>((sobol_seed_words(layout.dimensions) + 3) / 4);
    if (device_sobol) sobol_nibbles = sobol_nibble_table();
    stats.shadow_passes_per_light.assign(scene.lights.size(), 0);
    if (options.ring_size < 1 || options.max_samples_per_submission < 1 || options.shadow_resolution < 1) {
        throw std::invalid_argument("Vulkan renderer: ring size, samples per submission and shadow resolution must be >= 1");
    }
    if (options.coarse_shadow_resolution > options.shadow_resolution) {
        throw std::invalid_argument("Vulkan renderer: coarse shadow resolution " +
                                    std::to_string(options.coarse_shadow_resolution) + " exceeds the shadow resolution " +
                                    std::to_string(options.shadow_resolution) + " of the full-resolution level");
    }
    ctx = std::make_unique<VulkanContext>(options.context);
    const uint64_t atlas_width = uint64_t{HAB_SHADOW_TILES_X} * options.shadow_resolution;
    if (has_light() && atlas_width > ctx->limits().maxImageDimension2D) {
        throw std::invalid_argument("Vulkan renderer: shadow resolution " + std::to_string(options.shadow_resolution) +
                                    " too large: its atlas of " + std::to_string(HAB_SHADOW_TILES_X) +
                                    " faces side by side would be " + std::to_string(atlas_width) +
                                    " texels wide, beyond the device's " +
                                    std::to_string(ctx->limits().maxImageDimension2D));
    }
    if (has_light()) {
        VkFormatProperties depth_features{};
        vkGetPhysicalDeviceFormatProperties(ctx->physical_device(), kDepthFormat, &depth_features);
        const VkFormatFeatureFlags needed =
            VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT;
        if ((depth_features.optimalTilingFeatures & needed) != needed) {
            throw std::runtime_error("Vulkan device '" + ctx->device_info().name +
                                     "' cannot sample D32_SFLOAT depth images, which the shadow maps are");
        }
        const uint64_t atlas_bytes = uint64_t{HAB_SHADOW_TILES_Y} * atlas_width * options.shadow_resolution * 4 *
                                     std::max<uint64_t>(total_light_samples_of(scene), 1);
        const uint64_t limit = physical_memory_bytes() / 2;
        if (limit > 0 && atlas_bytes > limit) {
            throw std::invalid_argument(
                "Vulkan renderer: shadow resolution " + std::to_string(options.shadow_resolution) + " needs " +
                std::to_string(atlas_bytes >> 20) + " MiB of shadow maps (" +
                std::to_string(total_light_samples_of(scene)) + " light samples per pass), more than half of this "
                "machine's " + std::to_string(physical_memory_bytes() >> 20) + " MiB");
        }
    }
    if (has_light()) {
        const uint64_t k = std::max<uint64_t>(total_light_samples_of(scene), 1);
        const uint64_t sample_bytes = uint64_t{HAB_SHADOW_TILES_Y} * atlas_width * options.shadow_resolution * 4 * k;
        const uint64_t layer_limit =
            std::min(ctx->limits().maxImageArrayLayers, ctx->limits().maxFramebufferLayers) / k;
        // The atlas holds one group's cubes at a time (record renders a group's cubes, then its
        // passes): the largest group is that of the smallest faces, the coarse levels'.
        const uint32_t smallest_faces =
            options.coarse_shadow_resolution != 0 ? options.coarse_shadow_resolution : options.shadow_resolution;
        const uint64_t largest_group = options.batch_renderings ? shadow_group_samples(smallest_faces, k) : 1;
        shadow_batch = static_cast<uint32_t>(std::clamp<uint64_t>(
            std::min({largest_group, kShadowAtlasBudget / sample_bytes, layer_limit,
                      uint64_t{options.max_samples_per_submission}}),
            1, options.max_samples_per_submission));
    }
    upload_scene();
    create_pipelines();

    const VkDevice d = ctx->device();
    slots.resize(options.ring_size);
    std::vector<VkDescriptorSetLayout> layouts(slots.size(), set_layout);
    VkDescriptorSetAllocateInfo alloc{};
    alloc.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    alloc.descriptorPool = descriptor_pool;
    alloc.descriptorSetCount = static_cast<uint32_t>(layouts.size());
    alloc.pSetLayouts = layouts.data();
    std::vector<VkDescriptorSet> sets(slots.size());
    vk_check(vkAllocateDescriptorSets(d, &alloc, sets.data()), "vkAllocateDescriptorSets");
    mask = VulkanBuffer(*ctx, 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    for (size_t k = 0; k < slots.size(); ++k) {
        Slot& slot = slots[k];
        slot.set = sets[k];
        VkCommandBufferAllocateInfo cmd_info{};
        cmd_info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
        cmd_info.commandPool = ctx->command_pool();
        cmd_info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        cmd_info.commandBufferCount = 1;
        vk_check(vkAllocateCommandBuffers(d, &cmd_info, &slot.cmd), "vkAllocateCommandBuffers");
        VkFenceCreateInfo fence_info{};
        fence_info.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
        vk_check(vkCreateFence(d, &fence_info, nullptr, &slot.fence), "vkCreateFence");
        slot.readback = VulkanBuffer(*ctx, 16, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
        slot.pixel_t = VulkanBuffer(*ctx, 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
        slot.pixel_t_view = texel_view(slot.pixel_t);
        update_slot_descriptors(slot);
    }
    transition_shadow_initially();
}

void VulkanRenderer::Impl::check_device_limit(const char* what, uint64_t amount, uint64_t limit,
                                              const char* units) const {
    if (amount > limit) {
        throw std::invalid_argument("scene '" + scene.info.name + "' is too large for Vulkan device '" +
                                    ctx->device_info().name + "': " + what + " take " + std::to_string(amount) + " " +
                                    units + ", beyond its limit of " + std::to_string(limit) + " (" +
                                    std::to_string(scene.triangles.size()) + " triangles)");
    }
}

void VulkanRenderer::Impl::check_storage_buffer(const char* what, uint64_t bytes) const {
    check_device_limit(what, bytes, ctx->limits().maxStorageBufferRange, "bytes of storage buffer range");
}

void VulkanRenderer::Impl::check_texel_buffer(const char* what, uint64_t texels_needed) const {
    check_device_limit(what, texels_needed, ctx->limits().maxTexelBufferElements, "texel buffer elements");
}

void VulkanRenderer::Impl::upload_bvh(const std::vector<gpu::Vertex>& data) {
    // The corners exactly as the shader reads them from the vertex buffer (float), so that the
    // BVH path computes the brute-force path's edges p1 - p0, p2 - p0 bit for bit.
    const size_t count = data.size() / 3;
    std::vector<BvhTriangle> corners(count);
    std::vector<uint32_t> static_triangles, animated_triangles;
    for (size_t k = 0; k < count; ++k) {
        for (size_t c = 0; c < 3; ++c) {
            const gpu::vec4& p = data[3 * k + c].position;
            corners[k].p[c] = {p.x, p.y, p.z};
        }
        (data[3 * k].info.y >= 0 ? animated_triangles : static_triangles).push_back(static_cast<uint32_t>(k));
    }
    const Bvh bvh = build_bvh(corners, static_triangles, options.bvh);
    std::vector<gpu::vec4> nodes;
    for (const BvhNode& n : bvh.nodes) {
        nodes.push_back({n.lo[0], n.lo[1], n.lo[2], std::bit_cast<float>(n.a)});
        nodes.push_back({n.hi[0], n.hi[1], n.hi[2], std::bit_cast<float>(n.count)});
    }
    std::vector<gpu::vec4> entries;
    for (const uint32_t k : bvh.order) {
        const BvhTriangle& t = corners[k];
        entries.push_back({t.p[0][0], t.p[0][1], t.p[0][2], std::bit_cast<float>(static_cast<int32_t>(k))});
        entries.push_back({t.p[1][0] - t.p[0][0], t.p[1][1] - t.p[0][1], t.p[1][2] - t.p[0][2], 0.0f});
        entries.push_back({t.p[2][0] - t.p[0][0], t.p[2][1] - t.p[0][1], t.p[2][2] - t.p[0][2], 0.0f});
    }
    for (const uint32_t k : animated_triangles) {  // posed per pixel: only their index is read
        entries.push_back({0.0f, 0.0f, 0.0f, std::bit_cast<float>(static_cast<int32_t>(k))});
        entries.push_back({});
        entries.push_back({});
    }
    bvh_counts = {static_cast<int32_t>(bvh.nodes.size()), static_cast<int32_t>(bvh.order.size()),
                  static_cast<int32_t>(animated_triangles.size()), 0};
    if (nodes.empty()) nodes.push_back({});
    if (entries.empty()) entries.push_back({});
    upload_texel_buffer("its BVH's nodes", nodes, bvh_nodes, bvh_node_view);
    upload_texel_buffer("its BVH's triangles", entries, bvh_triangles, bvh_triangle_view);
}

void VulkanRenderer::Impl::upload_texel_buffer(const char* what, const std::vector<gpu::vec4>& texels_of,
                                               VulkanBuffer& buffer, VkBufferView& view) {
    check_texel_buffer(what, texels_of.size());
    const VkDeviceSize bytes = texels_of.size() * sizeof(gpu::vec4);
    buffer = VulkanBuffer(*ctx, bytes, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    std::memcpy(buffer.mapped(), texels_of.data(), bytes);
    buffer.flush();
    view = texel_view(buffer);
}

VkBufferView VulkanRenderer::Impl::texel_view(const VulkanBuffer& buffer) const {
    VkFormatProperties features{};
    vkGetPhysicalDeviceFormatProperties(ctx->physical_device(), VK_FORMAT_R32G32B32A32_UINT, &features);
    if ((features.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT) == 0) {
        throw std::runtime_error("Vulkan device '" + ctx->device_info().name +
                                 "' cannot read R32G32B32A32_UINT texel buffers, which the ray-cast pass does");
    }
    VkBufferView view = VK_NULL_HANDLE;
    VkBufferViewCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
    info.buffer = buffer.buffer();
    info.format = VK_FORMAT_R32G32B32A32_UINT;
    info.offset = 0;
    info.range = VK_WHOLE_SIZE;
    vk_check(vkCreateBufferView(ctx->device(), &info, nullptr, &view), "vkCreateBufferView");
    return view;
}

void VulkanRenderer::Impl::upload_scene() {
    // Occluders first, then the emitter triangles light by light (light j's shadow pass draws
    // everything but light j's own emitter: a light does not shadow its own samples).
    std::vector<gpu::Vertex> data;
    // Object ids (ALGORITHM.md §9): the scene's, and after them one per light for its emitter.
    int first_emitter_id = 0;
    for (const SceneTriangle& tri : scene.triangles) {
        if (!tri.emitter) first_emitter_id = std::max(first_emitter_id, tri.id + 1);
    }
    const auto add = [&](const SceneTriangle& tri) {
        const int id = tri.emitter ? first_emitter_id + tri.light : tri.id;
        for (size_t c = 0; c < 3; ++c) {
            data.push_back(gpu::Vertex{vec4_of(tri.p[c], 1.0), vec4_of(tri.normal, 0.0),
                                       vec4_of(tri.albedo, tri.emitter ? 1.0 : 0.0),
                                       {static_cast<float>(tri.uv[c][0]), static_cast<float>(tri.uv[c][1]), 0.0f, 0.0f},
                                       {tri.texture, tri.object, tri.emitter ? tri.light : 0, id}});
        }
    };
    for (const SceneTriangle& tri : scene.triangles) {
        if (!tri.emitter) add(tri);
    }
    occluder_vertex_count = static_cast<uint32_t>(data.size());
    light_ranges.assign(scene.lights.size(), LightRange{});
    total_light_samples = 0;
    for (size_t j = 0; j < scene.lights.size(); ++j) {
        LightRange& range = light_ranges[j];
        range.first_triangle = static_cast<uint32_t>(data.size() / 3);
        for (const SceneTriangle& tri : scene.triangles) {
            if (tri.emitter && tri.light == static_cast<int>(j)) add(tri);
        }
        range.triangles = static_cast<uint32_t>(data.size() / 3) - range.first_triangle;
        range.first_sample = total_light_samples;
        range.faces = shadow_faces_in_front(scene.lights[j].normal);
        total_light_samples += static_cast<uint32_t>(scene.lights[j].splitting());
    }
    vertex_count = static_cast<uint32_t>(data.size());
    std::vector<float> texel_data;
    for (const Texture& t : scene.textures) texel_data.insert(texel_data.end(), t.rgb.begin(), t.rgb.end());
    if (texel_data.empty()) texel_data.assign(4, 0.0f);
    check_storage_buffer("its textures", texel_data.size() * sizeof(float));
    texels = VulkanBuffer(*ctx, texel_data.size() * sizeof(float), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::memcpy(texels.mapped(), texel_data.data(), texel_data.size() * sizeof(float));
    texels.flush();
    check_storage_buffer("its triangles' vertices", data.size() * sizeof(gpu::Vertex));
    check_texel_buffer("its triangles' vertices", data.size() * sizeof(gpu::Vertex) / 16);
    upload_bvh(data);
    vertices = VulkanBuffer(*ctx, data.size() * sizeof(gpu::Vertex),
                            VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    std::memcpy(vertices.mapped(), data.data(), data.size() * sizeof(gpu::Vertex));
    vertices.flush();
    vertex_view = texel_view(vertices);
    uniforms = VulkanBuffer(*ctx, sizeof(gpu::SceneUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);
    stats.shadow_atlas_bytes = uint64_t{HAB_SHADOW_TILES_X} * options.shadow_resolution * HAB_SHADOW_TILES_Y *
                               options.shadow_resolution * 4 * shadow_layers();
    shadow_depth = VulkanImage(*ctx, HAB_SHADOW_TILES_X * options.shadow_resolution,
                               HAB_SHADOW_TILES_Y * options.shadow_resolution, shadow_layers(), kDepthFormat,
                               VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT |
                                   VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                               VK_IMAGE_ASPECT_DEPTH_BIT, true);
    VkSamplerCreateInfo s{};
    s.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO;
    s.magFilter = VK_FILTER_NEAREST;
    s.minFilter = VK_FILTER_NEAREST;
    s.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    s.addressModeU = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    s.addressModeV = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    s.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    s.maxLod = 0.0f;
    vk_check(vkCreateSampler(ctx->device(), &s, nullptr, &shadow_sampler), "vkCreateSampler");
}

// frag null: no fragment shader (a depth-only pass).
VkPipeline VulkanRenderer::Impl::create_pipeline(const char* vert, const char* frag, uint32_t color_attachments,
                                                 bool depth_test, VkCompareOp depth_compare) {
    GraphicsPipelineDesc desc;
    desc.vertex_shader = vert;
    desc.fragment_shader = frag;
    desc.colour_formats.assign(color_attachments, kColorFormat);
    desc.depth_format = kDepthFormat;
    desc.depth_test = depth_test;
    desc.depth_compare = depth_compare;
    desc.layout = pipeline_layout;
    return create_graphics_pipeline(*ctx, desc);
}

void VulkanRenderer::Impl::create_pipelines() {
    const VkDevice d = ctx->device();
    const VkShaderStageFlags both = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    const VkDescriptorSetLayoutBinding bindings[] = {
        {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, both, nullptr},
        {1, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, both, nullptr},
        {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {3, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {6, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {7, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {8, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
    };
    VkDescriptorSetLayoutCreateInfo set_info{};
    set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    set_info.bindingCount = static_cast<uint32_t>(std::size(bindings));
    set_info.pBindings = bindings;
    vk_check(vkCreateDescriptorSetLayout(d, &set_info, nullptr, &set_layout), "vkCreateDescriptorSetLayout");
    VkPushConstantRange range{both, 0, sizeof(gpu::PassConstants)};
    VkPipelineLayoutCreateInfo layout_info{};
    layout_info.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    layout_info.setLayoutCount = 1;
    layout_info.pSetLayouts = &set_layout;
    layout_info.pushConstantRangeCount = 1;
    layout_info.pPushConstantRanges = &range;
    vk_check(vkCreatePipelineLayout(d, &layout_info, nullptr, &pipeline_layout), "vkCreatePipelineLayout");
    const uint32_t n = options.ring_size;
    const VkDescriptorPoolSize sizes[] = {
        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 3 * n},
        {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, n},
        {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 4 * n},
        {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, n},
    };
    VkDescriptorPoolCreateInfo pool_info{};
    pool_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    pool_info.maxSets = n;
    pool_info.poolSizeCount = static_cast<uint32_t>(std::size(sizes));
    pool_info.pPoolSizes = sizes;
    vk_check(vkCreateDescriptorPool(d, &pool_info, nullptr, &descriptor_pool), "vkCreateDescriptorPool");

    raster_pipeline = create_pipeline("scene.vert", "scene.frag", 1, true, VK_COMPARE_OP_LESS);
    raster_reflected_pipeline = create_pipeline("scene.vert", "scene_reflected.frag", 2, true, VK_COMPARE_OP_LESS);
    primary_pipeline = create_pipeline("scene.vert", "primary.frag", 3, true, VK_COMPARE_OP_LESS);
    // Depth only, reversed (z = near / w, cleared to 0 = nothing there): the nearest occluder wins.
    shadow_pipeline = create_pipeline("shadow.vert", nullptr, 0, true, VK_COMPARE_OP_GREATER);
    raycast_pipeline = create_pipeline("fullscreen.vert", "raycast.frag", 1, false, VK_COMPARE_OP_LESS);
}

void VulkanRenderer::Impl::update_slot_descriptors(Slot& slot) {
    const VkDescriptorBufferInfo vertex_info{vertices.buffer(), 0, VK_WHOLE_SIZE};
    const VkDescriptorBufferInfo uniform_info{uniforms.buffer(), 0, VK_WHOLE_SIZE};
    const VkDescriptorImageInfo shadow_info{shadow_sampler, shadow_depth.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    const VkDescriptorBufferInfo mask_info{mask.buffer(), 0, VK_WHOLE_SIZE};
    const VkDescriptorBufferInfo texel_info{texels.buffer(), 0, VK_WHOLE_SIZE};
    VkWriteDescriptorSet writes[9]{};
    for (uint32_t k = 0; k < 9; ++k) {
        writes[k].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        writes[k].dstSet = slot.set;
        writes[k].dstBinding = k;
        writes[k].descriptorCount = 1;
    }
    writes[0].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[0].pBufferInfo = &vertex_info;
    writes[1].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    writes[1].pBufferInfo = &uniform_info;
    writes[2].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    writes[2].pImageInfo = &shadow_info;
    writes[3].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    writes[3].pTexelBufferView = &slot.pixel_t_view;
    writes[4].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[4].pBufferInfo = &mask_info;
    writes[5].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[5].pBufferInfo = &texel_info;
    writes[6].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    writes[6].pTexelBufferView = &bvh_node_view;
    writes[7].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    writes[7].pTexelBufferView = &bvh_triangle_view;
    writes[8].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    writes[8].pTexelBufferView = &vertex_view;
    vkUpdateDescriptorSets(ctx->device(), 9, writes, 0, nullptr);
}

void VulkanRenderer::Impl::transition_shadow_initially() {
    // The raster pass's shader reads the shadow cubes through a descriptor in
    // SHADER_READ_ONLY_OPTIMAL; they are kept in that layout between shadow passes. Every layer
    // starts cleared to 0 (no occluder), which the faces never rendered (shadow_faces_in_front)
    // keep.
    Slot& slot = slots[0];
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(slot.cmd, &begin), "vkBeginCommandBuffer");
    image_barrier(slot.cmd, shadow_depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, shadow_layers(), VK_PIPELINE_STAGE_2_NONE,
                  VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                  VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    const VkClearDepthStencilValue nothing{0.0f, 0};
    const VkImageSubresourceRange all_layers{VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, shadow_layers()};
    vkCmdClearDepthStencilImage(slot.cmd, shadow_depth.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &nothing, 1,
                                &all_layers);
    image_barrier(slot.cmd, shadow_depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, shadow_layers(), VK_PIPELINE_STAGE_2_CLEAR_BIT,
                  VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                  VK_ACCESS_2_SHADER_SAMPLED_READ_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                  VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    vk_check(vkEndCommandBuffer(slot.cmd), "vkEndCommandBuffer");
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &slot.cmd;
    vk_check(vkQueueSubmit(ctx->queue(), 1, &submit, slot.fence), "vkQueueSubmit");
    vk_check(vkWaitForFences(ctx->device(), 1, &slot.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    vk_check(vkResetFences(ctx->device(), 1, &slot.fence), "vkResetFences");
}

void VulkanRenderer::Impl::ensure_capacity(const Target& target, uint32_t batch, uint32_t attachments, bool raycast,
                                           uint32_t need_layers) {
    // Called with nothing in flight.
    // The attachments reach the region's far corner (the whole target for a lattice level), and
    // a ray-cast submission's tiles; a raster pass's viewport is always the whole target's, and
    // may extend beyond them.
    uint32_t need_w = target.region_x + target.region_width, need_h = target.region_y + target.region_height;
    if (raycast) {  // the batch's tiles (record_raycast_tiles)
        const VkExtent2D tiled = raycast_tiled_extent(batch, target.region_width, target.region_height);
        need_w = std::max(need_w, tiled.width);
        need_h = std::max(need_h, tiled.height);
    }
    const auto color_image = [&](uint32_t w, uint32_t h, uint32_t layers) {
        return VulkanImage(*ctx, w, h, layers, kColorFormat,
                           VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
    };
    if (color.width() < need_w || color.height() < need_h || color.layers() < need_layers) {
        // Grown to cover both the old and the new need, unless that would be large (a small
        // target of many layers after a large one of few): then just the new need.
        uint32_t w = std::max(color.width(), need_w), h = std::max(color.height(), need_h);
        uint32_t layers = std::max(color.layers(), need_layers);
        if (uint64_t{w} * h * layers * 16 > kMaxTargetLayerBytes) {
            w = need_w;
            h = need_h;
            layers = need_layers;
        }
        color = color_image(w, h, layers);
        depth = VulkanImage(*ctx, w, h, layers, kDepthFormat,
                            VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                            VK_IMAGE_ASPECT_DEPTH_BIT);
        for (VulkanImage& image : extra_color) image.reset();  // made again at this size when needed
    }
    for (uint32_t a = 1; a < attachments; ++a) {
        VulkanImage& image = extra_color[a - 1];
        if (image.width() != color.width() || image.height() != color.height() || image.layers() != color.layers()) {
            image = color_image(color.width(), color.height(), color.layers());
        }
    }
    uint64_t image_bytes = uint64_t{depth.width()} * depth.height() * depth.layers() * 4;
    for (const VulkanImage* image : {&color, &extra_color[0], &extra_color[1]}) {
        image_bytes += uint64_t{image->width()} * image->height() * image->layers() * 16;
    }
    stats.target_image_bytes = image_bytes;
    stats.max_target_image_bytes = std::max(stats.max_target_image_bytes, image_bytes);
    const VkDeviceSize entries = static_cast<VkDeviceSize>(target.pixels()) * batch * attachments;
    bool mask_changed = false;
    if (mask.size() < target.pixels() * sizeof(uint32_t)) {
        mask = VulkanBuffer(*ctx, target.pixels() * sizeof(uint32_t), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        mask_changed = true;
    }
    for (Slot& slot : slots) {
        bool changed = mask_changed;
        if (slot.readback.size() < entries * 16) {
            slot.readback = VulkanBuffer(*ctx, entries * 16, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
        }
        const VkDeviceSize t_texels = device_sobol ? target.pixels() * seed_stride : entries * t_stride;
        if (slot.pixel_t.size() < t_texels * 16) {
            check_texel_buffer("the pixels' samples of one submission", t_texels);
            vkDestroyBufferView(ctx->device(), slot.pixel_t_view, nullptr);
            slot.pixel_t_view = VK_NULL_HANDLE;
            slot.seeds_of_request = 0;
            slot.pixel_t = VulkanBuffer(*ctx, t_texels * 16, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
            slot.pixel_t_view = texel_view(slot.pixel_t);
            changed = true;
        }
        if (changed) update_slot_descriptors(slot);
    }
    if (target.masked && raycast) {  // the ray-cast shader's mask
        auto* m = static_cast<uint32_t*>(mask.mapped());
        for (size_t k = 0; k < target.pixels(); ++k) m[k] = target.listed[k];
        mask.flush();
    } else if (target.masked) {  // the raster passes' depth mask
        if (depth_mask.size() < target.pixels() * sizeof(float)) {
            depth_mask = VulkanBuffer(*ctx, target.pixels() * sizeof(float), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
        }
        auto* z = static_cast<float*>(depth_mask.mapped());
        for (size_t k = 0; k < target.pixels(); ++k) z[k] = target.listed[k] != 0 ? 1.0f : 0.0f;
        depth_mask.flush();
    }
}

void VulkanRenderer::Impl::set_camera(const Lattice& lattice, int light) {
    const PinholeCamera& c = scene.camera;
    tan = film_tangents(c, lattice.width(), lattice.height());
    gpu::SceneUniforms u{};
    u.eye = vec4_of(c.eye, 1.0);
    u.right = vec4_of(c.right, tan.x);
    u.up = vec4_of(c.up, tan.y);
    u.forward = vec4_of(c.forward, c.near_clip);
    u.lens = {static_cast<float>(c.aperture_radius), static_cast<float>(c.focus_distance), 0.0f, 0.0f};
    for (size_t j = 0; j < scene.lights.size(); ++j) {
        const QuadLight& l = scene.lights[j];
        gpu::Light& g = u.lights[j];
        g.corner = vec4_of(l.corner, 0.0);
        g.edge_u = vec4_of(l.edge_u, l.splitting_u);
        g.edge_v = vec4_of(l.edge_v, l.splitting_v);
        g.normal = vec4_of(l.normal, l.area());
        g.radiance = vec4_of(l.radiance, 0.0);
        g.info = {static_cast<int32_t>(light_ranges[j].first_triangle), static_cast<int32_t>(light_ranges[j].triangles),
                  static_cast<int32_t>(light_ranges[j].first_sample), l.splitting()};
    }
    for (size_t k = 0; k < scene.animated.size(); ++k) {
        const AnimatedTransform& a = scene.animated[k];
        gpu::Object& o = u.objects[k];
        o.translate_open = vec4_of(a.open.translate, a.open.degrees);
        o.translate_close = vec4_of(a.close.translate, a.close.degrees);
        o.axis = vec4_of(a.open.axis, 0.0);
        o.scale_open = vec4_of(a.open.scale, 0.0);
        o.scale_close = vec4_of(a.close.scale, 0.0);
    }
    int32_t texel_offset = 0;
    for (size_t k = 0; k < scene.textures.size(); ++k) {
        const Texture& t = scene.textures[k];
        u.textures[k] = {texel_offset, t.width, t.height, 0};
        texel_offset += static_cast<int32_t>(t.rgb.size());
    }
    u.image = {lattice.width(), lattice.height(), static_cast<int32_t>(vertex_count / 3),
               static_cast<int32_t>(occluder_vertex_count / 3)};
    u.counts = {static_cast<int32_t>(scene.lights.size()), static_cast<int32_t>(scene.animated.size()), light,
                static_cast<int32_t>(device_sobol ? seed_stride : t_stride)};
    u.dims = {layout.light, layout.lens, layout.time, layout.dimensions};
    u.shadow = {kShadowNear, 0.0f, 1.5f, static_cast<float>(pass_shadow_resolution)};
    u.bvh = bvh_counts;
    if (device_sobol) std::copy(std::begin(sobol_nibbles), std::end(sobol_nibbles), std::begin(u.sobol_nibbles));
    std::memcpy(uniforms.mapped(), &u, sizeof(u));
    uniforms.flush();
}

void VulkanRenderer::Impl::record_shadow_cubes(VkCommandBuffer cmd, std::span<const gpu::PassConstants> passes,
                                               int light) {
    // One layered, depth-only dynamic rendering: every light sample j of every selected light of
    // every pass b into its layer (b · K + the light's first sample + j) of the shadow atlas, one
    // draw per face in front of the light (range.faces) into the face's tile (shadow.vert writes
    // gl_Layer); everything but the light's own emitter occludes. Each layer's draws are those of
    // a rendering of its own, in the same order, so the depths are the same bits.
    const uint32_t per_sample = std::max<uint32_t>(total_light_samples, 1);
    // A coarse level's smaller faces are the same tiles of res texels in the atlas's corner.
    const uint32_t res = pass_shadow_resolution;
    const VkExtent2D atlas{HAB_SHADOW_TILES_X * res, HAB_SHADOW_TILES_Y * res};
    begin_rendering(cmd, {}, shadow_depth.view(), atlas, {{0, 0}, atlas}, 0.0f, true, DepthStart::clear,
                    static_cast<uint32_t>(passes.size()) * per_sample);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, shadow_pipeline);
    for (int face = 0; face < HAB_SHADOW_FACES; ++face) {
        const VkRect2D tile{{static_cast<int32_t>((face % HAB_SHADOW_TILES_X) * res),
                             static_cast<int32_t>((face / HAB_SHADOW_TILES_X) * res)},
                            {res, res}};
        const VkViewport viewport{static_cast<float>(tile.offset.x), static_cast<float>(tile.offset.y),
                                  static_cast<float>(res), static_cast<float>(res), 0.0f, 1.0f};
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &tile);
        for (size_t b = 0; b < passes.size(); ++b) {
            for (int l = 0; l < static_cast<int>(scene.lights.size()); ++l) {
                if (light >= 0 && light != l) continue;
                const LightRange& range = light_ranges[static_cast<size_t>(l)];
                if ((range.faces >> face & 1) == 0) continue;
                const uint32_t skip_first = 3 * range.first_triangle;
                const uint32_t skip_end = 3 * (range.first_triangle + range.triangles);
                for (int j = 0; j < scene.lights[static_cast<size_t>(l)].splitting(); ++j) {
                    gpu::PassConstants face_pc = passes[b];
                    face_pc.target = {l, j, face, 0};
                    face_pc.control.w =
                        static_cast<int32_t>(static_cast<uint32_t>(b) * per_sample + range.first_sample + j);
                    vkCmdPushConstants(cmd, pipeline_layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                                       0, sizeof(face_pc), &face_pc);
                    if (skip_first > 0) vkCmdDraw(cmd, skip_first, 1, 0, 0);
                    if (skip_end < vertex_count) vkCmdDraw(cmd, vertex_count - skip_end, 1, skip_end, 0);
                }
            }
        }
    }
    vkCmdEndRendering(cmd);
    ++stats.shadow_renderings;
    for (int l = 0; l < static_cast<int>(scene.lights.size()); ++l) {
        if (light >= 0 && light != l) continue;
        const auto cubes = static_cast<uint64_t>(scene.lights[static_cast<size_t>(l)].splitting()) * passes.size();
        stats.shadow_passes += cubes;
        stats.shadow_passes_per_light[static_cast<size_t>(l)] += cubes;
        stats.shadow_passes_per_resolution[res] += cubes;
    }
}

void VulkanRenderer::Impl::attachments_for_rendering(VkCommandBuffer cmd, std::span<const VkImage> colour_images,
                                                     const Target* depth_mask_of, uint32_t layers) {
    // Their old contents are not needed (every rendering clears them). Layers [0, layers).
    for (const VkImage image : colour_images) {
        image_barrier(cmd, image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE,
                      VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                      VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
    }
    if (depth_mask_of != nullptr) {
        const Target& target = *depth_mask_of;
        image_barrier(cmd, depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                      VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                      VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
        std::vector<VkBufferImageCopy> copies(layers);  // the one mask into every layer
        for (uint32_t layer = 0; layer < layers; ++layer) {
            VkBufferImageCopy& copy = copies[layer];
            copy.bufferRowLength = target.region_width;
            copy.imageSubresource = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, layer, 1};
            copy.imageOffset = {static_cast<int32_t>(target.region_x), static_cast<int32_t>(target.region_y), 0};
            copy.imageExtent = {target.region_width, target.region_height, 1};
        }
        vkCmdCopyBufferToImage(cmd, depth_mask.buffer(), depth.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, layers,
                               copies.data());
        image_barrier(cmd, depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_PIPELINE_STAGE_2_COPY_BIT,
                      VK_ACCESS_2_TRANSFER_WRITE_BIT,
                      VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                      VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT,
                      VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
        return;
    }
    image_barrier(cmd, depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                  VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                  VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT,
                  VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
}

void VulkanRenderer::Impl::record_raycast_tiles(const Slot& slot, const Target& target, int32_t flags, VkImage image,
                                                const ColorAttachment& attachment) {
    // The slot's samples as tiles of one rendering (shared_layout.h): the same fragments and
    // values as one rendering per sample, and the readback in the same order (sample b's region
    // at b · pixels), so that decoding is unchanged.
    const VkCommandBuffer cmd = slot.cmd;
    const uint32_t width = target.region_width, height = target.region_height;
    const uint32_t tiles_x = raycast_tiles_per_row(slot.count);
    const uint32_t tiles_y = (slot.count + tiles_x - 1) / tiles_x;
    gpu::PassConstants pc{};
    pc.target = {static_cast<int32_t>(target.region_x), static_cast<int32_t>(target.region_y), target.stride,
                 static_cast<int32_t>(width)};
    pc.control = {static_cast<int32_t>(height), flags, 0, std::bit_cast<int32_t>(slot.first)};
    pc.eye = vec4_of(scene.camera.eye, 0.0);
    pc.pass_sample = {static_cast<float>(tiles_x), static_cast<float>(slot.count), 0.0f, 0.0f};
    attachments_for_rendering(cmd, std::span<const VkImage>(&image, 1));
    const VkRect2D area{{0, 0}, {tiles_x * width, tiles_y * height}};
    begin_rendering(cmd, std::span<const ColorAttachment>(&attachment, 1), depth.view(), area.extent, area);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, raycast_pipeline);
    vkCmdPushConstants(cmd, pipeline_layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(pc),
                       &pc);
    vkCmdDraw(cmd, 3, 1, 0, 0);
    vkCmdEndRendering(cmd);
    image_barrier(cmd, image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    std::vector<VkBufferImageCopy> copies(slot.count);
    for (uint32_t b = 0; b < slot.count; ++b) {
        VkBufferImageCopy& copy = copies[b];
        copy.bufferOffset = static_cast<VkDeviceSize>(b) * target.pixels() * 16;
        copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        copy.imageOffset = {static_cast<int32_t>(b % tiles_x * width), static_cast<int32_t>(b / tiles_x * height), 0};
        copy.imageExtent = {width, height, 1};
    }
    vkCmdCopyImageToBuffer(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, slot.readback.buffer(), slot.count,
                           copies.data());
    stats.passes += slot.count;
}

void VulkanRenderer::Impl::record(Slot& slot, const Lattice& lattice, const Target& target, bool raycast, PassKind kind,
                                  int light) {
    const VkCommandBuffer cmd = slot.cmd;
    vk_check(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(cmd, &begin), "vkBeginCommandBuffer");
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_layout, 0, 1, &slot.set, 0, nullptr);
    const bool primary = kind == PassKind::primary;
    const bool shadow = has_light() && !primary;  // a primary pass has no light (ray-cast passes return first)
    // HAB_FLAG_MASK: the ray-cast shader's mask; a raster pass masks a pixel list by depth.
    const int32_t flags = (target.masked && raycast ? HAB_FLAG_MASK : 0) | (has_light() ? HAB_FLAG_LIGHT : 0) |
                          (scene.textures.empty() ? 0 : HAB_FLAG_TEXTURES) |
                          (scene.animated.empty() ? 0 : HAB_FLAG_MOTION) |
                          (options.raycast_brute_force ? HAB_FLAG_BRUTE_FORCE : 0) |
                          (raycast && device_sobol ? HAB_FLAG_DEVICE_SOBOL : 0) |
                          static_cast<int32_t>(options.debug_flags);
    const size_t readback_pixels = target.readback_pixels();
    const uint32_t attachments = attachments_of(kind);
    const VkPipeline pipeline = kind == PassKind::primary           ? primary_pipeline
                                : kind == PassKind::shade_reflected ? raster_reflected_pipeline
                                                                    : raster_pipeline;  // raster passes
    // A primary pass's "nothing here": depth +inf, object -1 (ALGORITHM.md §9).
    const float inf = std::numeric_limits<float>::infinity();
    std::array<ColorAttachment, 3> colors{};
    const VkImage images[3] = {color.image(), extra_color[0].image(), extra_color[1].image()};
    colors[0] = {color.view(), {{0.0f, 0.0f, 0.0f, primary ? inf : 0.0f}}};
    if (attachments > 1) colors[1] = {extra_color[0].view(), {{0.0f, 0.0f, 0.0f, primary ? -1.0f : 0.0f}}};
    if (attachments > 2) colors[2] = {extra_color[1].view(), {{0.0f, 0.0f, 0.0f, 0.0f}}};
    const uint64_t shared_stream = 0;

    if (raycast) {
        record_raycast_tiles(slot, target, flags, images[0], colors[0]);
        memory_barrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                       VK_ACCESS_2_HOST_READ_BIT);
        vk_check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
        return;
    }
    // Every pass's constants first: a group's shadow cubes are rendered before its passes.
    std::vector<gpu::PassConstants> passes(slot.count);
    for (uint32_t b = 0; b < slot.count; ++b) {
        const uint32_t i = slot.first + b;
        gpu::PassConstants& pc = passes[b];
        pc.target = {static_cast<int32_t>(target.region_x), static_cast<int32_t>(target.region_y), target.stride,
                     static_cast<int32_t>(target.region_width)};
        pc.control = {static_cast<int32_t>(target.region_height), flags, 0, 0};
        pc.eye = vec4_of(scene.camera.eye, 0.0);
        double lens_x = 0.0, lens_y = 0.0;
        if (layout.lens >= 0) {
            const Vec2d disk = concentric_disk(sampler->sample(i, layout.lens, shared_stream),
                                               sampler->sample(i, layout.lens + 1, shared_stream));
            lens_x = scene.camera.aperture_radius * disk[0];
            lens_y = scene.camera.aperture_radius * disk[1];
            Vec3f eye = scene.camera.eye;
            for (int k = 0; k < 3; ++k) eye[k] += lens_x * scene.camera.right[k] + lens_y * scene.camera.up[k];
            pc.eye = vec4_of(eye, 0.0);
        }
        const float t0 = sampler->sample(i, 0, shared_stream), t1 = sampler->sample(i, 1, shared_stream);
        pc.clip_from_world = jittered_projection(scene.camera, tan, lattice, target, t0, t1, lens_x, lens_y);
        // The film offset of the pass for the fragment shader's view ray (scene.frag).
        pc.pass_sample.w = t0;
        pc.eye.w = t1;
        if (layout.time >= 0) pc.pass_sample.z = sampler->sample(i, layout.time, shared_stream);
        if (shadow) {
            pc.pass_sample.x = sampler->sample(i, layout.light, shared_stream);
            pc.pass_sample.y = sampler->sample(i, layout.light + 1, shared_stream);
        }
    }
    // The submission's passes in groups (each its own without options.batch_renderings):
    // the group's shadow cubes in one layered rendering (pass b - first's light samples from layer
    // (b - first) · K on), then its passes as layers of one rendering (pass b - first into layer
    // b - first: scene.vert writes gl_Layer). Each layer's rasterization and arithmetic are those
    // of a rendering of its own, so grouping changes no bit.
    const uint32_t per_sample = std::max<uint32_t>(total_light_samples, 1);
    const uint32_t group = std::min(rendering_group, slot.count);
    const VkRect2D region{{static_cast<int32_t>(target.region_x), static_cast<int32_t>(target.region_y)},
                          {target.region_width, target.region_height}};
    for (uint32_t first = 0; first < slot.count; first += group) {
        const uint32_t layers = std::min(group, slot.count - first);
        const std::span<const gpu::PassConstants> members = std::span<const gpu::PassConstants>(passes).subspan(first, layers);
        if (shadow) {
            image_barrier(cmd, shadow_depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, shadow_layers(),
                          VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                          VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                          VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT,
                          VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
            record_shadow_cubes(cmd, members, light);
            image_barrier(cmd, shadow_depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, shadow_layers(),
                          VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                          VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                          VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
        }
        attachments_for_rendering(cmd, std::span<const VkImage>(images, attachments), target.masked ? &target : nullptr,
                                  layers);
        begin_rendering(cmd, std::span<const ColorAttachment>(colors.data(), attachments), depth.view(),
                        {target.width, target.height}, region, 1.0f, false,
                        target.masked ? DepthStart::load : DepthStart::clear, layers);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
        for (uint32_t b = first; b < first + layers; ++b) {
            gpu::PassConstants pc = passes[b];
            pc.control.z = static_cast<int32_t>(b - first);                                // its layer
            pc.control.w = shadow ? static_cast<int32_t>((b - first) * per_sample) : 0;  // its cubes' first layer
            vkCmdPushConstants(cmd, pipeline_layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                               sizeof(pc), &pc);
            vkCmdDraw(cmd, vertex_count, 1, 0, 0);
        }
        vkCmdEndRendering(cmd);
        // The region whole, or only the tiles that hold listed pixels (read_back_listed_tiles).
        const ReadbackTile whole{target.region_x, target.region_y, target.region_width, target.region_height, 0};
        const std::span<const ReadbackTile> tiles =
            target.readback_tiles.empty() ? std::span<const ReadbackTile>(&whole, 1) : target.readback_tiles;
        std::vector<VkBufferImageCopy> copies(static_cast<size_t>(layers) * tiles.size());
        for (uint32_t a = 0; a < attachments; ++a) {
            image_barrier(cmd, images[a], VK_IMAGE_ASPECT_COLOR_BIT, layers,
                          VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                          VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT,
                          VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
            // Pass b's attachment a at ((b · attachments) + a) · readback_pixels, tile by tile.
            size_t c = 0;
            for (uint32_t b = first; b < first + layers; ++b) {
                const VkDeviceSize block = (static_cast<VkDeviceSize>(b) * attachments + a) * readback_pixels;
                for (const ReadbackTile& tile : tiles) {
                    VkBufferImageCopy& copy = copies[c++];
                    copy = VkBufferImageCopy{};
                    copy.bufferOffset = (block + tile.offset) * 16;
                    copy.bufferRowLength = tile.width;
                    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, b - first, 1};
                    copy.imageOffset = {static_cast<int32_t>(tile.x), static_cast<int32_t>(tile.y), 0};
                    copy.imageExtent = {tile.width, tile.height, 1};
                }
            }
            vkCmdCopyImageToBuffer(cmd, images[a], VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, slot.readback.buffer(),
                                   static_cast<uint32_t>(copies.size()), copies.data());
        }
        ++stats.target_renderings;
    }
    stats.passes += slot.count;
    if (primary) stats.primary_passes += slot.count;
    memory_barrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                   VK_ACCESS_2_HOST_READ_BIT);
    vk_check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
}

const float* VulkanRenderer::Impl::wait_for(Slot& slot) {
    vk_check(vkWaitForFences(ctx->device(), 1, &slot.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    vk_check(vkResetFences(ctx->device(), 1, &slot.fence), "vkResetFences");
    slot.in_flight = false;
    slot.readback.invalidate();
    return static_cast<const float*>(slot.readback.mapped());
}

namespace {

// Replaces NaN/Inf channels by 0; true when there was one.
}  // namespace

template <class Decode>
void VulkanRenderer::Impl::run_passes(const Lattice& lattice, const Target& target, const ShadeRequest& request,
                                      bool raycast, PassKind kind, int light, Decode decode) {
    const bool per_pixel = request.stream == SampleStream::per_pixel;
    const uint32_t attachments = attachments_of(kind);
    const VkDeviceSize pass_bytes = static_cast<VkDeviceSize>(target.pixels()) * 16 * attachments;
    uint32_t batch = static_cast<uint32_t>(std::clamp<VkDeviceSize>(
        kMaxReadbackBytes / pass_bytes, 1, std::min(options.max_samples_per_submission, request.sample_count())));
    if (!raycast) batch = std::min(batch, ctx->limits().maxFramebufferLayers);  // a submission's passes are layers
    if (raycast) {  // the batch's tiles within the device's image and framebuffer sides
        const VkPhysicalDeviceLimits& limits = ctx->limits();
        const uint32_t side = std::min({limits.maxImageDimension2D, limits.maxFramebufferWidth,
                                        limits.maxFramebufferHeight, limits.maxViewportDimensions[0],
                                        limits.maxViewportDimensions[1]});
        while (batch > 1) {
            const VkExtent2D tiled = raycast_tiled_extent(batch, target.region_width, target.region_height);
            if (tiled.width <= side && tiled.height <= side) break;
            batch = (batch + 1) / 2;
        }
    }
    pass_shadow_resolution = shadow_resolution_of_stride(target.stride);
    const bool shadow = !raycast && kind != PassKind::primary && has_light();
    rendering_group = raycast ? 1 : passes_per_rendering(batch, shadow, target, attachments);
    ensure_capacity(target, batch, attachments, raycast, rendering_group);
    set_camera(lattice, light);
    const int dims = sampler->dimensions();
    const int entry_floats = 4 * static_cast<int>(t_stride);

    // Target pixel -> padded pixel, for the per-pixel t uploads (only shaded pixels need one).
    std::vector<uint32_t> shaded_targets;
    std::vector<uint64_t> streams;
    if (raycast) {
        for (size_t k = 0; k < target.pixels(); ++k) {
            if (target.masked && target.listed[k] == 0) continue;
            const int a = static_cast<int>(target.region_x + k % target.region_width);
            const int b = static_cast<int>(target.region_y + k / target.region_width);
            shaded_targets.push_back(static_cast<uint32_t>(k));
            streams.push_back(per_pixel ? pixel_stream(a * target.stride, b * target.stride) : 0);
        }
    }
    // With device_sobol, each shaded pixel's seed words instead, once per request: the shader
    // computes every sample from them.
    std::vector<uint32_t> seeds;
    const uint64_t serial = ++requests;
    if (raycast && device_sobol) {
        const size_t words = size_t{4} * seed_stride;
        const auto used = static_cast<size_t>(sobol_seed_words(dims));
        seeds.assign(target.pixels() * words, 0u);
        for (size_t j = 0; j < shaded_targets.size(); ++j) {
            sobol_stream_seeds(sampler->seed(), streams[j], dims,
                               std::span<uint32_t>(seeds.data() + shaded_targets[j] * words, used));
        }
    }

    try {
        for (uint32_t first = request.first_sample; first < request.end_sample;) {
            const uint32_t count = std::min(batch, request.end_sample - first);
            Slot& slot = slots[next_slot];
            next_slot = (next_slot + 1) % slots.size();
            if (slot.in_flight) decode(slot, wait_for(slot));
            slot.first = first;
            slot.count = count;
            if (raycast && device_sobol) {
                if (slot.seeds_of_request != serial) {
                    std::memcpy(slot.pixel_t.mapped(), seeds.data(), seeds.size() * sizeof(uint32_t));
                    slot.pixel_t.flush();
                    slot.seeds_of_request = serial;
                }
            } else if (raycast) {
                auto* t = static_cast<float*>(slot.pixel_t.mapped());
                for (uint32_t b = 0; b < count; ++b) {
                    const uint32_t i = first + b;
                    for (size_t j = 0; j < shaded_targets.size(); ++j) {
                        float* e = t + (static_cast<size_t>(b) * target.pixels() + shaded_targets[j]) *
                                           static_cast<size_t>(entry_floats);
                        for (int d = 0; d < entry_floats; ++d) e[d] = d < dims ? sampler->sample(i, d, streams[j]) : 0.0f;
                    }
                }
                slot.pixel_t.flush();
            }
            record(slot, lattice, target, raycast, kind, light);
            VkSubmitInfo submit{};
            submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
            submit.commandBufferCount = 1;
            submit.pCommandBuffers = &slot.cmd;
            vk_check(vkQueueSubmit(ctx->queue(), 1, &submit, slot.fence), "vkQueueSubmit");
            slot.in_flight = true;
            ++stats.submissions;
            first += count;
        }
        // Collect in submission order.
        for (size_t k = 0; k < slots.size(); ++k) {
            Slot& slot = slots[(next_slot + k) % slots.size()];
            if (slot.in_flight) decode(slot, wait_for(slot));
        }
    } catch (...) {
        vkDeviceWaitIdle(ctx->device());
        for (Slot& slot : slots) {
            if (slot.in_flight) vkResetFences(ctx->device(), 1, &slot.fence);
            slot.in_flight = false;
        }
        throw;
    }
}

VulkanRenderer::VulkanRenderer(TriangleScene scene, std::shared_ptr<const Sampler> sampler,
                               VulkanRendererOptions options)
    : impl_(std::make_unique<Impl>(std::move(scene), std::move(sampler), options)) {
    impl_->init();
}

VulkanRenderer::~VulkanRenderer() = default;

const SceneInfo& VulkanRenderer::scene() const { return impl_->scene.info; }
uint32_t VulkanRenderer::shadow_resolution() const { return impl_->options.shadow_resolution; }
uint32_t VulkanRenderer::shadow_resolution_of_stride(int stride) const {
    return impl_->shadow_resolution_of_stride(stride);
}

const VulkanRenderStats& VulkanRenderer::stats() const { return impl_->stats; }
const VulkanContext& VulkanRenderer::context() const { return *impl_->ctx; }

void VulkanRenderer::shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    impl_->shade(impl_->options.light, lattice, request, out);
}

void VulkanRenderer::shade_light(int light, const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    if (light < -1 || light >= light_count()) {
        throw std::invalid_argument("scene '" + impl_->scene.info.name + "': no light " + std::to_string(light) +
                                    " (it has " + std::to_string(light_count()) + ")");
    }
    impl_->shade(light, lattice, request, out);
}

void VulkanRenderer::primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) {
    impl_->primary(impl_->options.light, lattice, request, out);
}

void VulkanRenderer::primary_light(int light, const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) {
    if (light < -1 || light >= light_count()) {
        throw std::invalid_argument("scene '" + impl_->scene.info.name + "': no light " + std::to_string(light) +
                                    " (it has " + std::to_string(light_count()) + ")");
    }
    impl_->primary(light, lattice, request, out);
}

int VulkanRenderer::light_count() const { return static_cast<int>(impl_->scene.lights.size()); }

VulkanLightRenderer::VulkanLightRenderer(VulkanRenderer& renderer, int light) : renderer_(renderer), light_(light) {
    if (light < 0 || light >= renderer.light_count()) {
        throw std::invalid_argument("scene '" + renderer.scene().name + "': no light " + std::to_string(light) +
                                    " (it has " + std::to_string(renderer.light_count()) + ")");
    }
}

void VulkanRenderer::Impl::shade(int light, const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    if (request.end_sample <= request.first_sample) {
        throw std::invalid_argument("empty sample range [" + std::to_string(request.first_sample) + ", " +
                                    std::to_string(request.end_sample) + ")");
    }
    const bool raycast = request.stream == SampleStream::per_pixel || options.raycast_shared_stream;
    if (request.reflected && raycast) {
        throw std::invalid_argument("Vulkan renderer: D (demodulated shading) comes from the raster pass, the shared "
                                    "stream only");
    }
    out.pixels = resolve_pixels(lattice, request.pixels);
    out.first_sample = request.first_sample;
    out.sample_count = request.sample_count();
    const size_t entries = out.pixels.size() * out.sample_count;
    out.radiance.assign(entries, Rgb{});
    out.depth.assign(entries, 0.0f);
    out.reflected.assign(request.reflected ? entries : 0, Rgb{});
    if (out.pixels.empty()) return;
    const Target target = raycast ? make_target(lattice, request.pixels, out.pixels)
                                  : read_back_listed_tiles(make_target(lattice, request.pixels, out.pixels),
                                                           options.readback_tile);
    const PassKind kind = request.reflected ? PassKind::shade_reflected : PassKind::shade;
    run_passes(lattice, target, request, raycast, kind, light,
               [&](const Slot& slot, const float* data) {
                   stats.nonfinite_samples += decode_shade(slot.first, slot.count, data, target, request.reflected, out);
               });
    stats.shaded_samples += entries;
}

void VulkanRenderer::Impl::primary(int light, const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) {
    if (request.end_sample <= request.first_sample) {
        throw std::invalid_argument("empty sample range [" + std::to_string(request.first_sample) + ", " +
                                    std::to_string(request.end_sample) + ")");
    }
    if (request.stream != SampleStream::shared) {
        throw std::invalid_argument("Vulkan renderer: primary passes are raster passes of the shared stream");
    }
    out.pixels = resolve_pixels(lattice, request.pixels);
    out.first_sample = request.first_sample;
    out.sample_count = request.sample_count();
    out.hits.assign(out.pixels.size() * out.sample_count, PrimarySample{});
    if (out.pixels.empty()) return;
    const Target target =
        read_back_listed_tiles(make_target(lattice, request.pixels, out.pixels), options.readback_tile);
    run_passes(lattice, target, request, false, PassKind::primary, light,
               [&](const Slot& slot, const float* data) { decode_primary(slot.first, slot.count, data, target, out); });
}

RigidPose pose_at(const AnimatedTransform& motion, double tau) {
    RigidPose p;
    const auto lerp = [tau](double a, double b) { return a + (b - a) * tau; };
    for (int k = 0; k < 3; ++k) {
        p.translate[k] = lerp(motion.open.translate[k], motion.close.translate[k]);
        p.scale[k] = lerp(motion.open.scale[k], motion.close.scale[k]);
    }
    p.axis = motion.open.axis;
    p.degrees = lerp(motion.open.degrees, motion.close.degrees);
    return p;
}

namespace {

// R(axis, degrees) · v (Rodrigues), as object_pose in shaders/common.glsl.
Vec3f rotate(const RigidPose& pose, const Vec3f& v) {
    const double theta = pose.degrees * std::numbers::pi / 180.0;
    const double c = std::cos(theta), s = std::sin(theta), ic = 1.0 - c;
    const Vec3f& a = pose.axis;
    const double r[3][3] = {{c + ic * a[0] * a[0], ic * a[0] * a[1] - s * a[2], ic * a[0] * a[2] + s * a[1]},
                            {ic * a[1] * a[0] + s * a[2], c + ic * a[1] * a[1], ic * a[1] * a[2] - s * a[0]},
                            {ic * a[2] * a[0] - s * a[1], ic * a[2] * a[1] + s * a[0], c + ic * a[2] * a[2]}};
    Vec3f out{};
    for (int i = 0; i < 3; ++i) out[i] = r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2];
    return out;
}

}  // namespace

Vec3f apply_pose(const RigidPose& pose, const Vec3f& x) {
    const Vec3f r = rotate(pose, {pose.scale[0] * x[0], pose.scale[1] * x[1], pose.scale[2] * x[2]});
    return {pose.translate[0] + r[0], pose.translate[1] + r[1], pose.translate[2] + r[2]};
}

Vec3f apply_pose_to_normal(const RigidPose& pose, const Vec3f& n) {
    const Vec3f r = rotate(pose, {n[0] / pose.scale[0], n[1] / pose.scale[1], n[2] / pose.scale[2]});
    const double l = length(r);
    return {r[0] / l, r[1] / l, r[2] / l};
}

}  // namespace hab

#include "raster/vulkan_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "raster/vulkan_shaders.hpp"
#include "shaders/shared_layout.h"

namespace hab {

namespace {

constexpr VkFormat kColorFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
constexpr VkFormat kShadowFormat = VK_FORMAT_R32_SFLOAT;
constexpr VkDeviceSize kMaxReadbackBytes = VkDeviceSize{32} << 20;  // per ring slot
constexpr float kShadowFar = 100.0f;

gpu::vec4 vec4_of(const Vec3f& v, double w) {
    return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]), static_cast<float>(w)};
}

double dot3(const Vec3f& a, const Vec3f& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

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

// Where request pixels land in the target: target pixel (a, b) <-> padded pixel
// (origin + (a, b) * stride).
struct Target {
    int origin_x = 0, origin_y = 0, stride = 1;
    uint32_t width = 0, height = 0;
    bool masked = false;
    std::vector<uint32_t> index;  // per request pixel: b * width + a
    std::vector<uint8_t> listed;  // per target pixel, when masked
    size_t pixels() const { return static_cast<size_t>(width) * height; }
};

Target make_target(const Lattice& lattice, const PixelSet& set, const std::vector<Pixel>& pixels) {
    Target t;
    if (set.whole_level) {
        t.stride = lattice.stride(set.level);
        t.width = static_cast<uint32_t>(lattice.level_width(set.level));
        t.height = static_cast<uint32_t>(lattice.level_height(set.level));
        t.index.reserve(pixels.size());
        for (const Pixel& p : pixels) {
            t.index.push_back(static_cast<uint32_t>(p.y / t.stride) * t.width + static_cast<uint32_t>(p.x / t.stride));
        }
        return t;
    }
    int x0 = pixels[0].x, x1 = pixels[0].x, y0 = pixels[0].y, y1 = pixels[0].y;
    for (const Pixel& p : pixels) {
        x0 = std::min(x0, p.x);
        x1 = std::max(x1, p.x);
        y0 = std::min(y0, p.y);
        y1 = std::max(y1, p.y);
    }
    t.origin_x = x0;
    t.origin_y = y0;
    t.width = static_cast<uint32_t>(x1 - x0 + 1);
    t.height = static_cast<uint32_t>(y1 - y0 + 1);
    t.listed.assign(t.pixels(), 0);
    t.index.reserve(pixels.size());
    size_t distinct = 0;
    for (const Pixel& p : pixels) {
        const uint32_t i = static_cast<uint32_t>(p.y - y0) * t.width + static_cast<uint32_t>(p.x - x0);
        t.index.push_back(i);
        if (t.listed[i] == 0) ++distinct;
        t.listed[i] = 1;
    }
    t.masked = distinct < t.pixels();
    return t;
}

}  // namespace

struct VulkanRenderer::Impl {
    TriangleScene scene;
    std::shared_ptr<const Sampler> sampler;
    VulkanRendererOptions options;
    VulkanRenderStats stats;
    uint32_t vertex_count = 0;
    uint32_t occluder_vertex_count = 0;
    double tan_x = 0, tan_y = 0;  // set per lattice (they depend on W / H)

    std::unique_ptr<VulkanContext> ctx;  // first member with Vulkan objects: destroyed last
    VulkanBuffer vertices;
    VulkanBuffer uniforms;
    VulkanBuffer mask;
    VulkanImage color, depth, shadow_color, shadow_depth;
    VkSampler shadow_sampler = VK_NULL_HANDLE;
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
    VkDescriptorPool descriptor_pool = VK_NULL_HANDLE;
    VkPipeline raster_pipeline = VK_NULL_HANDLE;
    VkPipeline shadow_pipeline = VK_NULL_HANDLE;
    VkPipeline raycast_pipeline = VK_NULL_HANDLE;

    struct Slot {
        VkCommandBuffer cmd = VK_NULL_HANDLE;
        VkFence fence = VK_NULL_HANDLE;
        VkDescriptorSet set = VK_NULL_HANDLE;
        VulkanBuffer readback;   // RGBA32F per target pixel and sample of the batch
        VulkanBuffer pixel_t;    // vec4 t per target pixel and sample (ray-cast passes)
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
            slot.pixel_t.reset();
        }
        for (VkPipeline p : {raycast_pipeline, shadow_pipeline, raster_pipeline}) {
            if (p != VK_NULL_HANDLE) vkDestroyPipeline(d, p, nullptr);
        }
        if (descriptor_pool != VK_NULL_HANDLE) vkDestroyDescriptorPool(d, descriptor_pool, nullptr);
        if (pipeline_layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(d, pipeline_layout, nullptr);
        if (set_layout != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(d, set_layout, nullptr);
        if (shadow_sampler != VK_NULL_HANDLE) vkDestroySampler(d, shadow_sampler, nullptr);
        shadow_depth.reset();
        shadow_color.reset();
        depth.reset();
        color.reset();
        mask.reset();
        uniforms.reset();
        vertices.reset();
    }

    bool has_light() const { return !scene.lights.empty(); }
    uint32_t shadow_layers() const {
        return HAB_SHADOW_FACES * static_cast<uint32_t>(has_light() ? scene.lights[0].splitting() : 1);
    }

    void init();
    void upload_scene();
    void create_pipelines();
    VkPipeline create_pipeline(const char* vert, const char* frag, VkFormat color_format, bool depth_test,
                               uint32_t view_mask);
    void transition_shadow_initially();
    void ensure_capacity(const Target& target, uint32_t batch);
    void update_slot_descriptors(Slot& slot);
    void set_camera(const Lattice& lattice);
    gpu::mat4 jittered_projection(const Lattice& lattice, const Target& target, double t0, double t1) const;
    void record(Slot& slot, const Lattice& lattice, const Target& target, bool raycast, uint64_t shared_stream);
    void collect(Slot& slot, const Target& target, ShadeResult& out);
};

void VulkanRenderer::Impl::init() {
    if (!sampler) throw std::invalid_argument("scene '" + scene.info.name + "' needs a sampler");
    const int expected = scene.info.sample_dimensions;
    if (sampler->dimensions() != expected) {
        throw std::invalid_argument("scene '" + scene.info.name + "' needs " + std::to_string(expected) +
                                    " sample dimensions but the sampler has " + std::to_string(sampler->dimensions()));
    }
    if (expected != (has_light() ? 4 : 2)) {
        throw std::invalid_argument("scene '" + scene.info.name + "' declares " + std::to_string(expected) +
                                    " sample dimensions; a pinhole static scene takes 2 pixel dimensions plus 2 for "
                                    "its area light when it has one");
    }
    if (scene.lights.size() > 1 || !scene.textures.empty() || !scene.animated.empty() || scene.camera.thin_lens()) {
        throw std::invalid_argument("scene '" + scene.info.name + "': several lights, textures, animation and a thin lens are not rendered yet");
    }
    if (has_light() && (scene.lights[0].splitting_u < 1 || scene.lights[0].splitting_v < 1 ||
                        scene.lights[0].splitting() > HAB_MAX_SPLITTING)) {
        throw std::invalid_argument("scene '" + scene.info.name + "': light splitting " +
                                    std::to_string(scene.lights[0].splitting_u) + "x" +
                                    std::to_string(scene.lights[0].splitting_v) + " must be 1 to " +
                                    std::to_string(HAB_MAX_SPLITTING) + " light samples");
    }
    if (scene.triangles.empty()) throw std::invalid_argument("scene '" + scene.info.name + "' has no triangles");
    if (options.ring_size < 1 || options.max_samples_per_submission < 1 || options.shadow_resolution < 1) {
        throw std::invalid_argument("Vulkan renderer: ring size, samples per submission and shadow resolution must be >= 1");
    }
    ctx = std::make_unique<VulkanContext>(options.context);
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
        slot.pixel_t = VulkanBuffer(*ctx, 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        update_slot_descriptors(slot);
    }
    transition_shadow_initially();
}

void VulkanRenderer::Impl::upload_scene() {
    // Occluders first, the light's emitter triangles last (the shadow pass draws the first
    // occluder_vertex_count vertices; the light does not shadow its own samples).
    std::vector<gpu::Vertex> data;
    for (int pass = 0; pass < 2; ++pass) {
        for (const SceneTriangle& tri : scene.triangles) {
            if (tri.emitter != (pass == 1)) continue;
            for (const Vec3f& p : tri.p) {
                data.push_back(gpu::Vertex{vec4_of(p, 1.0), vec4_of(tri.normal, 0.0),
                                           vec4_of(tri.albedo, tri.emitter ? 1.0 : 0.0)});
            }
        }
        if (pass == 0) occluder_vertex_count = static_cast<uint32_t>(data.size());
    }
    vertex_count = static_cast<uint32_t>(data.size());
    vertices = VulkanBuffer(*ctx, data.size() * sizeof(gpu::Vertex), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::memcpy(vertices.mapped(), data.data(), data.size() * sizeof(gpu::Vertex));
    vertices.flush();
    uniforms = VulkanBuffer(*ctx, sizeof(gpu::SceneUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);
    shadow_color = VulkanImage(*ctx, options.shadow_resolution, options.shadow_resolution, shadow_layers(),
                               kShadowFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT,
                               VK_IMAGE_ASPECT_COLOR_BIT);
    shadow_depth = VulkanImage(*ctx, options.shadow_resolution, options.shadow_resolution, shadow_layers(),
                               kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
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

VkPipeline VulkanRenderer::Impl::create_pipeline(const char* vert, const char* frag, VkFormat color_format,
                                                 bool depth_test, uint32_t view_mask) {
    const VkDevice d = ctx->device();
    VkShaderModule modules[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
    const char* names[2] = {vert, frag};
    VkPipeline pipeline = VK_NULL_HANDLE;
    try {
        for (int k = 0; k < 2; ++k) {
            const std::span<const uint32_t> code = embedded_shader(names[k]);
            VkShaderModuleCreateInfo info{};
            info.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
            info.codeSize = code.size() * sizeof(uint32_t);
            info.pCode = code.data();
            const VkResult r = vkCreateShaderModule(d, &info, nullptr, &modules[k]);
            if (r != VK_SUCCESS) {
                throw std::runtime_error(std::string("Vulkan: shader ") + names[k] + " failed to load: " + vk_result_name(r));
            }
        }
        VkPipelineShaderStageCreateInfo stages[2]{};
        for (int k = 0; k < 2; ++k) {
            stages[k].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
            stages[k].stage = k == 0 ? VK_SHADER_STAGE_VERTEX_BIT : VK_SHADER_STAGE_FRAGMENT_BIT;
            stages[k].module = modules[k];
            stages[k].pName = "main";
        }
        VkPipelineVertexInputStateCreateInfo vertex_input{};
        vertex_input.sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO;
        VkPipelineInputAssemblyStateCreateInfo assembly{};
        assembly.sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO;
        assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
        VkPipelineViewportStateCreateInfo viewport{};
        viewport.sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO;
        viewport.viewportCount = 1;
        viewport.scissorCount = 1;
        VkPipelineRasterizationStateCreateInfo raster{};
        raster.sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO;
        raster.polygonMode = VK_POLYGON_MODE_FILL;
        raster.cullMode = VK_CULL_MODE_NONE;
        raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
        raster.lineWidth = 1.0f;
        VkPipelineMultisampleStateCreateInfo multisample{};
        multisample.sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO;
        multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
        VkPipelineDepthStencilStateCreateInfo depth_state{};
        depth_state.sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO;
        depth_state.depthTestEnable = depth_test ? VK_TRUE : VK_FALSE;
        depth_state.depthWriteEnable = depth_test ? VK_TRUE : VK_FALSE;
        depth_state.depthCompareOp = VK_COMPARE_OP_LESS;
        VkPipelineColorBlendAttachmentState blend_attachment{};
        blend_attachment.colorWriteMask = color_format == kShadowFormat
                                              ? VK_COLOR_COMPONENT_R_BIT
                                              : VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT |
                                                    VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
        VkPipelineColorBlendStateCreateInfo blend{};
        blend.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO;
        blend.attachmentCount = 1;
        blend.pAttachments = &blend_attachment;
        const VkDynamicState dynamic_states[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
        VkPipelineDynamicStateCreateInfo dynamic{};
        dynamic.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO;
        dynamic.dynamicStateCount = 2;
        dynamic.pDynamicStates = dynamic_states;
        VkPipelineRenderingCreateInfo rendering{};
        rendering.sType = VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO;
        rendering.viewMask = view_mask;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachmentFormats = &color_format;
        rendering.depthAttachmentFormat = kDepthFormat;
        VkGraphicsPipelineCreateInfo info{};
        info.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO;
        info.pNext = &rendering;
        info.stageCount = 2;
        info.pStages = stages;
        info.pVertexInputState = &vertex_input;
        info.pInputAssemblyState = &assembly;
        info.pViewportState = &viewport;
        info.pRasterizationState = &raster;
        info.pMultisampleState = &multisample;
        info.pDepthStencilState = &depth_state;
        info.pColorBlendState = &blend;
        info.pDynamicState = &dynamic;
        info.layout = pipeline_layout;
        vk_check(vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline),
                 (std::string("vkCreateGraphicsPipelines (") + vert + ", " + frag + ")").c_str());
    } catch (...) {
        for (VkShaderModule m : modules) {
            if (m != VK_NULL_HANDLE) vkDestroyShaderModule(d, m, nullptr);
        }
        throw;
    }
    for (VkShaderModule m : modules) vkDestroyShaderModule(d, m, nullptr);
    return pipeline;
}

void VulkanRenderer::Impl::create_pipelines() {
    const VkDevice d = ctx->device();
    const VkShaderStageFlags both = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    const VkDescriptorSetLayoutBinding bindings[] = {
        {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, both, nullptr},
        {1, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, both, nullptr},
        {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
    };
    VkDescriptorSetLayoutCreateInfo set_info{};
    set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    set_info.bindingCount = 5;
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
        {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, n},
    };
    VkDescriptorPoolCreateInfo pool_info{};
    pool_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    pool_info.maxSets = n;
    pool_info.poolSizeCount = 3;
    pool_info.pPoolSizes = sizes;
    vk_check(vkCreateDescriptorPool(d, &pool_info, nullptr, &descriptor_pool), "vkCreateDescriptorPool");

    raster_pipeline = create_pipeline("scene.vert", "scene.frag", kColorFormat, true, 0);
    shadow_pipeline = create_pipeline("shadow.vert", "shadow.frag", kShadowFormat, true, 0);
    raycast_pipeline = create_pipeline("fullscreen.vert", "raycast.frag", kColorFormat, false, 0);
}

void VulkanRenderer::Impl::update_slot_descriptors(Slot& slot) {
    const VkDescriptorBufferInfo vertex_info{vertices.buffer(), 0, VK_WHOLE_SIZE};
    const VkDescriptorBufferInfo uniform_info{uniforms.buffer(), 0, VK_WHOLE_SIZE};
    const VkDescriptorImageInfo shadow_info{shadow_sampler, shadow_color.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    const VkDescriptorBufferInfo t_info{slot.pixel_t.buffer(), 0, VK_WHOLE_SIZE};
    const VkDescriptorBufferInfo mask_info{mask.buffer(), 0, VK_WHOLE_SIZE};
    VkWriteDescriptorSet writes[5]{};
    for (uint32_t k = 0; k < 5; ++k) {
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
    writes[3].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[3].pBufferInfo = &t_info;
    writes[4].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[4].pBufferInfo = &mask_info;
    vkUpdateDescriptorSets(ctx->device(), 5, writes, 0, nullptr);
}

void VulkanRenderer::Impl::transition_shadow_initially() {
    // The raster pass's shader reads the shadow cube through a descriptor in
    // SHADER_READ_ONLY_OPTIMAL; it is kept in that layout between shadow passes.
    Slot& slot = slots[0];
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(slot.cmd, &begin), "vkBeginCommandBuffer");
    image_barrier(slot.cmd, shadow_color.image(), VK_IMAGE_ASPECT_COLOR_BIT, shadow_layers(), VK_PIPELINE_STAGE_2_NONE,
                  VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                  VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    vk_check(vkEndCommandBuffer(slot.cmd), "vkEndCommandBuffer");
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &slot.cmd;
    vk_check(vkQueueSubmit(ctx->queue(), 1, &submit, slot.fence), "vkQueueSubmit");
    vk_check(vkWaitForFences(ctx->device(), 1, &slot.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    vk_check(vkResetFences(ctx->device(), 1, &slot.fence), "vkResetFences");
}

void VulkanRenderer::Impl::ensure_capacity(const Target& target, uint32_t batch) {
    // Called with nothing in flight.
    if (color.width() < target.width || color.height() < target.height) {
        const uint32_t w = std::max(color.width(), target.width), h = std::max(color.height(), target.height);
        color = VulkanImage(*ctx, w, h, 1, kColorFormat,
                            VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                            VK_IMAGE_ASPECT_COLOR_BIT);
        depth = VulkanImage(*ctx, w, h, 1, kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                            VK_IMAGE_ASPECT_DEPTH_BIT);
    }
    const VkDeviceSize entries = static_cast<VkDeviceSize>(target.pixels()) * batch;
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
        if (slot.pixel_t.size() < entries * 16) {
            slot.pixel_t = VulkanBuffer(*ctx, entries * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
            changed = true;
        }
        if (changed) update_slot_descriptors(slot);
    }
    if (target.masked) {
        auto* m = static_cast<uint32_t*>(mask.mapped());
        for (size_t k = 0; k < target.pixels(); ++k) m[k] = target.listed[k];
        mask.flush();
    }
}

void VulkanRenderer::Impl::set_camera(const Lattice& lattice) {
    const PinholeCamera& c = scene.camera;
    const double w = lattice.width(), h = lattice.height();
    const double tan_half = std::tan(c.fov_degrees * std::numbers::pi / 360.0);
    // fov_axis "smaller": the field of view spans the smaller image axis.
    if (w <= h) {
        tan_x = tan_half;
        tan_y = tan_half * h / w;
    } else {
        tan_y = tan_half;
        tan_x = tan_half * w / h;
    }
    gpu::SceneUniforms u{};
    u.eye = vec4_of(c.eye, 1.0);
    u.right = vec4_of(c.right, tan_x);
    u.up = vec4_of(c.up, tan_y);
    u.forward = vec4_of(c.forward, c.near_clip);
    if (has_light()) {
        const QuadLight& l = scene.lights[0];
        u.light_corner = vec4_of(l.corner, 1.0);
        u.light_edge_u = vec4_of(l.edge_u, l.splitting_u);
        u.light_edge_v = vec4_of(l.edge_v, l.splitting_v);
        u.light_normal = vec4_of(l.normal, l.area());
        u.light_radiance = vec4_of(l.radiance, 0.0);
    }
    u.image = {lattice.width(), lattice.height(), static_cast<int32_t>(vertex_count / 3),
               static_cast<int32_t>(occluder_vertex_count / 3)};
    u.shadow = {1e-3f, kShadowFar, 1.5f, static_cast<float>(options.shadow_resolution)};
    std::memcpy(uniforms.mapped(), &u, sizeof(u));
    uniforms.flush();
}

gpu::mat4 VulkanRenderer::Impl::jittered_projection(const Lattice& lattice, const Target& target, double t0,
                                                    double t1) const {
    // clip = (xv / tan_x, -yv / tan_y, (zv - n) f / (f - n), zv) for view coordinates
    // xv = d·right, yv = d·up, zv = d·forward, d = p - eye; then the film -> target affine map:
    // target pixel centre a + 1/2 <-> film x = origin + a·stride + t0 (and likewise in y).
    const PinholeCamera& c = scene.camera;
    const double n = c.near_clip, f = c.far_clip;
    const double s = target.stride;
    const double W = lattice.width(), H = lattice.height();
    const double tw = target.width, th = target.height;
    const double sx = W / (s * tw), ox = W / (s * tw) + (1.0 - 2.0 * (target.origin_x + t0) / s) / tw - 1.0;
    const double sy = H / (s * th), oy = H / (s * th) + (1.0 - 2.0 * (target.origin_y + t1) / s) / th - 1.0;
    // rows of clip_from_view, then composed with view_from_world.
    double rows[4][3];
    for (int k = 0; k < 3; ++k) {
        const double xv = c.right[k] / tan_x, yv = -c.up[k] / tan_y, zv = c.forward[k];
        rows[0][k] = sx * xv + ox * zv;
        rows[1][k] = sy * yv + oy * zv;
        rows[2][k] = zv * f / (f - n);
        rows[3][k] = zv;
    }
    const double ez[4] = {0, 0, -n * f / (f - n), 0};
    gpu::mat4 m{};
    for (int r = 0; r < 4; ++r) {
        const Vec3f row{rows[r][0], rows[r][1], rows[r][2]};
        const double translation = -dot3(row, c.eye) + ez[r];
        for (int k = 0; k < 3; ++k) m.m[k * 4 + r] = static_cast<float>(rows[r][k]);
        m.m[12 + r] = static_cast<float>(translation);
    }
    return m;
}

void VulkanRenderer::Impl::record(Slot& slot, const Lattice& lattice, const Target& target, bool raycast,
                                  uint64_t shared_stream) {
    const VkCommandBuffer cmd = slot.cmd;
    vk_check(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(cmd, &begin), "vkBeginCommandBuffer");
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_layout, 0, 1, &slot.set, 0, nullptr);
    const bool shadow = has_light() && !raycast;
    const int32_t flags = (target.masked ? HAB_FLAG_MASK : 0) | (has_light() ? HAB_FLAG_LIGHT : 0) |
                          static_cast<int32_t>(options.debug_flags);
    const size_t target_pixels = target.pixels();

    for (uint32_t b = 0; b < slot.count; ++b) {
        const uint32_t i = slot.first + b;
        gpu::PassConstants pc{};
        pc.target = {target.origin_x, target.origin_y, target.stride, static_cast<int32_t>(target.width)};
        pc.control = {static_cast<int32_t>(target.height), flags, static_cast<int32_t>(b * target_pixels), 0};
        if (!raycast) {
            pc.clip_from_world = jittered_projection(lattice, target, sampler->sample(i, 0, shared_stream),
                                                     sampler->sample(i, 1, shared_stream));
        }
        if (shadow) {
            pc.light_sample = {sampler->sample(i, 2, shared_stream), sampler->sample(i, 3, shared_stream), 0.0f, 0.0f};

            image_barrier(cmd, shadow_color.image(), VK_IMAGE_ASPECT_COLOR_BIT, shadow_layers(),
                          VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_NONE,
                          VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                          VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
            image_barrier(cmd, shadow_depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, shadow_layers(),
                          VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                          VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                          VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT,
                          VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
            // One rendering per cube face and light sample (push constant control.w = layer).
            for (int face = 0; face < static_cast<int>(shadow_layers()); ++face) {
                VkRenderingAttachmentInfo color_att{};
                color_att.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
                color_att.imageView = shadow_color.layer_view(static_cast<uint32_t>(face));
                color_att.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
                color_att.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
                color_att.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
                color_att.clearValue.color = {{kShadowFar * 2.0f, 0, 0, 0}};
                VkRenderingAttachmentInfo depth_att{};
                depth_att.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
                depth_att.imageView = shadow_depth.layer_view(static_cast<uint32_t>(face));
                depth_att.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
                depth_att.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
                depth_att.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
                depth_att.clearValue.depthStencil = {1.0f, 0};
                VkRenderingInfo rendering{};
                rendering.sType = VK_STRUCTURE_TYPE_RENDERING_INFO;
                rendering.renderArea = {{0, 0}, {options.shadow_resolution, options.shadow_resolution}};
                rendering.layerCount = 1;
                rendering.colorAttachmentCount = 1;
                rendering.pColorAttachments = &color_att;
                rendering.pDepthAttachment = &depth_att;
                vkCmdBeginRendering(cmd, &rendering);
                vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, shadow_pipeline);
                const float r = static_cast<float>(options.shadow_resolution);
                const VkViewport vp{0, 0, r, r, 0, 1};
                const VkRect2D sc{{0, 0}, {options.shadow_resolution, options.shadow_resolution}};
                vkCmdSetViewport(cmd, 0, 1, &vp);
                vkCmdSetScissor(cmd, 0, 1, &sc);
                gpu::PassConstants face_pc = pc;
                face_pc.control.w = face;
                vkCmdPushConstants(cmd, pipeline_layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                                   sizeof(face_pc), &face_pc);
                vkCmdDraw(cmd, occluder_vertex_count, 1, 0, 0);
                vkCmdEndRendering(cmd);
            }
            image_barrier(cmd, shadow_color.image(), VK_IMAGE_ASPECT_COLOR_BIT, shadow_layers(),
                          VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                          VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                          VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
            stats.shadow_passes += static_cast<uint64_t>(scene.lights[0].splitting());
        }

        image_barrier(cmd, color.image(), VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_PIPELINE_STAGE_2_COPY_BIT,
                      VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                      VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                      VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
        image_barrier(cmd, depth.image(), VK_IMAGE_ASPECT_DEPTH_BIT, 1, VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                      VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                      VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                      VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT,
                      VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
        VkRenderingAttachmentInfo color_att{};
        color_att.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
        color_att.imageView = color.view();
        color_att.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        color_att.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        color_att.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        color_att.clearValue.color = {{0, 0, 0, 0}};
        VkRenderingAttachmentInfo depth_att{};
        depth_att.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
        depth_att.imageView = depth.view();
        depth_att.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depth_att.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depth_att.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        depth_att.clearValue.depthStencil = {1.0f, 0};
        VkRenderingInfo rendering{};
        rendering.sType = VK_STRUCTURE_TYPE_RENDERING_INFO;
        rendering.renderArea = {{0, 0}, {target.width, target.height}};
        rendering.layerCount = 1;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachments = &color_att;
        rendering.pDepthAttachment = &depth_att;
        vkCmdBeginRendering(cmd, &rendering);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, raycast ? raycast_pipeline : raster_pipeline);
        const VkViewport vp{0, 0, static_cast<float>(target.width), static_cast<float>(target.height), 0, 1};
        const VkRect2D sc{{0, 0}, {target.width, target.height}};
        vkCmdSetViewport(cmd, 0, 1, &vp);
        vkCmdSetScissor(cmd, 0, 1, &sc);
        vkCmdPushConstants(cmd, pipeline_layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                           sizeof(pc), &pc);
        vkCmdDraw(cmd, raycast ? 3 : vertex_count, 1, 0, 0);
        vkCmdEndRendering(cmd);
        image_barrier(cmd, color.image(), VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                      VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                      VK_ACCESS_2_TRANSFER_READ_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                      VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
        VkBufferImageCopy region{};
        region.bufferOffset = static_cast<VkDeviceSize>(b) * target_pixels * 16;
        region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        region.imageExtent = {target.width, target.height, 1};
        vkCmdCopyImageToBuffer(cmd, color.image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, slot.readback.buffer(), 1,
                               &region);
        ++stats.passes;
    }
    memory_barrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                   VK_ACCESS_2_HOST_READ_BIT);
    vk_check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
}

void VulkanRenderer::Impl::collect(Slot& slot, const Target& target, ShadeResult& out) {
    vk_check(vkWaitForFences(ctx->device(), 1, &slot.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    vk_check(vkResetFences(ctx->device(), 1, &slot.fence), "vkResetFences");
    slot.in_flight = false;
    slot.readback.invalidate();
    const float* data = static_cast<const float*>(slot.readback.mapped());
    const size_t target_pixels = target.pixels();
    // Results are pixel-major, the readback pass-major: go through the pixels in blocks small
    // enough that a block's entries for every pass of the batch stay in cache.
    constexpr size_t kBlock = 64;
    for (size_t k0 = 0; k0 < out.pixels.size(); k0 += kBlock) {
        const size_t k1 = std::min(out.pixels.size(), k0 + kBlock);
        for (uint32_t b = 0; b < slot.count; ++b) {
            const uint32_t i = slot.first + b;
            const float* pass = data + static_cast<size_t>(b) * target_pixels * 4;
            for (size_t k = k0; k < k1; ++k) {
                const float* v = pass + static_cast<size_t>(target.index[k]) * 4;
                Rgb radiance{{v[0], v[1], v[2]}};
                float d = v[3];
                if (!all_finite(radiance) || !std::isfinite(d)) {
                    ++stats.nonfinite_samples;
                    for (int c = 0; c < kChannels; ++c) {
                        if (!std::isfinite(radiance[c])) radiance[c] = 0.0f;
                    }
                    if (!std::isfinite(d)) d = 0.0f;
                }
                out.radiance[out.index(k, i)] = radiance;
                out.depth[out.index(k, i)] = d;
            }
        }
    }
}

VulkanRenderer::VulkanRenderer(TriangleScene scene, std::shared_ptr<const Sampler> sampler,
                               VulkanRendererOptions options)
    : impl_(std::make_unique<Impl>(std::move(scene), std::move(sampler), options)) {
    impl_->init();
}

VulkanRenderer::~VulkanRenderer() = default;

const SceneInfo& VulkanRenderer::scene() const { return impl_->scene.info; }
const VulkanRenderStats& VulkanRenderer::stats() const { return impl_->stats; }
const VulkanContext& VulkanRenderer::context() const { return *impl_->ctx; }

void VulkanRenderer::shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    if (request.end_sample <= request.first_sample) {
        throw std::invalid_argument("empty sample range [" + std::to_string(request.first_sample) + ", " +
                                    std::to_string(request.end_sample) + ")");
    }
    Impl& m = *impl_;
    out.pixels = resolve_pixels(lattice, request.pixels);
    out.first_sample = request.first_sample;
    out.sample_count = request.sample_count();
    const size_t entries = out.pixels.size() * out.sample_count;
    out.radiance.assign(entries, Rgb{});
    out.depth.assign(entries, 0.0f);
    if (out.pixels.empty()) return;

    const Target target = make_target(lattice, request.pixels, out.pixels);
    const bool per_pixel = request.stream == SampleStream::per_pixel;
    const bool raycast = per_pixel || m.options.raycast_shared_stream;
    const VkDeviceSize pass_bytes = static_cast<VkDeviceSize>(target.pixels()) * 16;
    const uint32_t batch = static_cast<uint32_t>(std::clamp<VkDeviceSize>(
        kMaxReadbackBytes / pass_bytes, 1, std::min(m.options.max_samples_per_submission, out.sample_count)));
    m.ensure_capacity(target, batch);
    m.set_camera(lattice);
    const int dims = m.sampler->dimensions();

    // Target pixel -> padded pixel, for the per-pixel t uploads (only shaded pixels need one).
    std::vector<uint32_t> shaded_targets;
    std::vector<uint64_t> streams;
    if (raycast) {
        for (size_t k = 0; k < target.pixels(); ++k) {
            if (target.masked && target.listed[k] == 0) continue;
            const int a = static_cast<int>(k % target.width), b = static_cast<int>(k / target.width);
            shaded_targets.push_back(static_cast<uint32_t>(k));
            streams.push_back(per_pixel ? pixel_stream(target.origin_x + a * target.stride,
                                                       target.origin_y + b * target.stride)
                                        : 0);
        }
    }

    try {
        for (uint32_t first = request.first_sample; first < request.end_sample;) {
            const uint32_t count = std::min(batch, request.end_sample - first);
            Impl::Slot& slot = m.slots[m.next_slot];
            m.next_slot = (m.next_slot + 1) % m.slots.size();
            if (slot.in_flight) m.collect(slot, target, out);
            slot.first = first;
            slot.count = count;
            if (raycast) {
                auto* t = static_cast<float*>(slot.pixel_t.mapped());
                for (uint32_t b = 0; b < count; ++b) {
                    const uint32_t i = first + b;
                    for (size_t j = 0; j < shaded_targets.size(); ++j) {
                        float* e = t + (static_cast<size_t>(b) * target.pixels() + shaded_targets[j]) * 4;
                        for (int d = 0; d < 4; ++d) e[d] = d < dims ? m.sampler->sample(i, d, streams[j]) : 0.0f;
                    }
                }
                slot.pixel_t.flush();
            }
            m.record(slot, lattice, target, raycast, 0);
            VkSubmitInfo submit{};
            submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
            submit.commandBufferCount = 1;
            submit.pCommandBuffers = &slot.cmd;
            vk_check(vkQueueSubmit(m.ctx->queue(), 1, &submit, slot.fence), "vkQueueSubmit");
            slot.in_flight = true;
            ++m.stats.submissions;
            first += count;
        }
        // Collect in submission order.
        for (size_t k = 0; k < m.slots.size(); ++k) {
            Impl::Slot& slot = m.slots[(m.next_slot + k) % m.slots.size()];
            if (slot.in_flight) m.collect(slot, target, out);
        }
    } catch (...) {
        vkDeviceWaitIdle(m.ctx->device());
        for (Impl::Slot& slot : m.slots) {
            if (slot.in_flight) vkResetFences(m.ctx->device(), 1, &slot.fence);
            slot.in_flight = false;
        }
        throw;
    }
    m.stats.shaded_samples += entries;
}

}  // namespace hab

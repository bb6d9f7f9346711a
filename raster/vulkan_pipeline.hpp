#pragma once
// Graphics pipelines for dynamic rendering, as every pipeline here is made: shaders embedded at
// build time (raster/vulkan_shaders.hpp), no vertex input (the shaders read their buffers),
// a triangle list, viewport and scissor dynamic, no culling, one sample. What differs between
// the renderer's passes and the window's overlay is this description.
#include <vector>

#include "raster/vulkan_context.hpp"

namespace hab {

struct GraphicsPipelineDesc {
    const char* vertex_shader = nullptr;    // an embedded shader's name, "scene.vert"
    const char* fragment_shader = nullptr;  // null: depth only
    std::vector<VkFormat> colour_formats;   // one per colour attachment
    VkFormat depth_format = VK_FORMAT_UNDEFINED;
    bool depth_test = false;  // test and write
    VkCompareOp depth_compare = VK_COMPARE_OP_LESS;
    bool blend_over = false;  // colour · alpha + attachment · (1 − alpha), alpha written as it is
    VkPipelineLayout layout = VK_NULL_HANDLE;
};

// Throws std::runtime_error naming the shaders when a module or the pipeline cannot be made.
VkPipeline create_graphics_pipeline(const VulkanContext& context, const GraphicsPipelineDesc& desc);

}  // namespace hab

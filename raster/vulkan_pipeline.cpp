#include "raster/vulkan_pipeline.hpp"

#include <array>
#include <stdexcept>
#include <string>

#include "raster/vulkan_shaders.hpp"

namespace hab {

VkPipeline create_graphics_pipeline(const VulkanContext& context, const GraphicsPipelineDesc& desc) {
    const VkDevice d = context.device();
    VkShaderModule modules[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
    const char* names[2] = {desc.vertex_shader, desc.fragment_shader};
    const std::string what = std::string(desc.vertex_shader) + ", " +
                             (desc.fragment_shader != nullptr ? desc.fragment_shader : "depth only");
    VkPipeline pipeline = VK_NULL_HANDLE;
    try {
        const uint32_t stage_count = desc.fragment_shader != nullptr ? 2 : 1;
        for (uint32_t k = 0; k < stage_count; ++k) {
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
        for (uint32_t k = 0; k < stage_count; ++k) {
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
        depth_state.depthTestEnable = desc.depth_test ? VK_TRUE : VK_FALSE;
        depth_state.depthWriteEnable = desc.depth_test ? VK_TRUE : VK_FALSE;
        depth_state.depthCompareOp = desc.depth_compare;
        std::vector<VkPipelineColorBlendAttachmentState> blend_attachments(desc.colour_formats.size());
        for (VkPipelineColorBlendAttachmentState& a : blend_attachments) {
            a.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
            if (desc.blend_over) {
                a.blendEnable = VK_TRUE;
                a.srcColorBlendFactor = VK_BLEND_FACTOR_SRC_ALPHA;
                a.dstColorBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
                a.colorBlendOp = VK_BLEND_OP_ADD;
                a.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
                a.dstAlphaBlendFactor = VK_BLEND_FACTOR_ZERO;
                a.alphaBlendOp = VK_BLEND_OP_ADD;
            }
        }
        const auto colour_count = static_cast<uint32_t>(desc.colour_formats.size());
        VkPipelineColorBlendStateCreateInfo blend{};
        blend.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO;
        blend.attachmentCount = colour_count;
        blend.pAttachments = colour_count > 0 ? blend_attachments.data() : nullptr;
        const VkDynamicState dynamic_states[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
        VkPipelineDynamicStateCreateInfo dynamic{};
        dynamic.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO;
        dynamic.dynamicStateCount = 2;
        dynamic.pDynamicStates = dynamic_states;
        VkPipelineRenderingCreateInfo rendering{};
        rendering.sType = VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO;
        rendering.colorAttachmentCount = colour_count;
        rendering.pColorAttachmentFormats = colour_count > 0 ? desc.colour_formats.data() : nullptr;
        rendering.depthAttachmentFormat = desc.depth_format;
        VkGraphicsPipelineCreateInfo info{};
        info.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO;
        info.pNext = &rendering;
        info.stageCount = stage_count;
        info.pStages = stages;
        info.pVertexInputState = &vertex_input;
        info.pInputAssemblyState = &assembly;
        info.pViewportState = &viewport;
        info.pRasterizationState = &raster;
        info.pMultisampleState = &multisample;
        info.pDepthStencilState = &depth_state;
        info.pColorBlendState = &blend;
        info.pDynamicState = &dynamic;
        info.layout = desc.layout;
        vk_check(vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline),
                 ("vkCreateGraphicsPipelines (" + what + ")").c_str());
    } catch (...) {
        for (VkShaderModule m : modules) {
            if (m != VK_NULL_HANDLE) vkDestroyShaderModule(d, m, nullptr);
        }
        throw;
    }
    for (VkShaderModule m : modules) vkDestroyShaderModule(d, m, nullptr);
    return pipeline;
}

}  // namespace hab

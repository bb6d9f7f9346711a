#include "cli/display_window.hpp"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "cli/overlay_font.hpp"
#include "raster/vulkan_pipeline.hpp"

namespace hab {

struct DisplayWindow::Swapchain {
    VkSwapchainKHR handle = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkExtent2D extent{};
    std::vector<VkImage> images;
    std::vector<VkImageView> views;            // the overlay renders into them
    std::vector<VkSemaphore> render_finished;  // one per image: presentation may still hold one
};

// The overlay's pipeline (for the swapchain's format) and its one buffer of words: the font,
// the palette, the cells (shaders/overlay.frag).
struct DisplayWindow::OverlayPipeline {
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VulkanBuffer words;
};

namespace {

std::string glfw_error() {
    const char* description = nullptr;
    glfwGetError(&description);
    return description != nullptr ? description : "no reason given";
}

// shaders/overlay.frag's push constants.
struct OverlayPanel {
    int32_t origin[2];
    int32_t grid[2];
    int32_t palette_offset;
    int32_t cells_offset;
    int32_t padding;
    int32_t first_glyph;
};
constexpr int kOverlayMargin = 8;   // pixels between the window's edge and the panel
constexpr int kOverlayPadding = 6;  // pixels between the panel's edge and its text
constexpr int kPaletteOffset = static_cast<int>(overlay_font::kWords.size());
constexpr int kCellsOffset = kPaletteOffset + 3 * kMaxOverlayColours;

VkSemaphore make_semaphore(VkDevice device) {
    VkSemaphoreCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
    VkSemaphore semaphore = VK_NULL_HANDLE;
    vk_check(vkCreateSemaphore(device, &info, nullptr, &semaphore), "vkCreateSemaphore");
    return semaphore;
}

}  // namespace

DisplayWindow::DisplayWindow(const std::string& title, int width, int height, const VulkanContextOptions& options) {
    try {
        if (glfwInit() != GLFW_TRUE) {
            const char* display = std::getenv("DISPLAY");
            throw std::runtime_error(std::string("no display to open a window on (DISPLAY=") +
                                     (display != nullptr ? display : "unset") + "): " + glfw_error() +
                                     "; the headless commands need none");
        }
        if (glfwVulkanSupported() != GLFW_TRUE) throw std::runtime_error("the window system offers no Vulkan: " + glfw_error());
        VulkanContextOptions with_surface = options;
        uint32_t count = 0;
        const char** required = glfwGetRequiredInstanceExtensions(&count);
        for (uint32_t i = 0; i < count; ++i) with_surface.instance_extensions.emplace_back(required[i]);
        with_surface.device_extensions.emplace_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);

        glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
        window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
        if (window_ == nullptr) throw std::runtime_error("cannot open a window: " + glfw_error());
        glfwSetWindowUserPointer(window_, this);
        glfwSetKeyCallback(window_, &DisplayWindow::on_key);
        glfwSetFramebufferSizeCallback(window_, &DisplayWindow::on_resize);

        context_ = std::make_unique<VulkanContext>(with_surface);
        vk_check(glfwCreateWindowSurface(context_->instance(), window_, nullptr, &surface_), "glfwCreateWindowSurface");
        VkBool32 can_present = VK_FALSE;
        vk_check(vkGetPhysicalDeviceSurfaceSupportKHR(context_->physical_device(), context_->queue_family(), surface_,
                                                      &can_present),
                 "vkGetPhysicalDeviceSurfaceSupportKHR");
        if (can_present != VK_TRUE) {
            throw std::runtime_error("Vulkan device " + context_->device_info().name + " cannot present to this window");
        }
        VkCommandBufferAllocateInfo allocate{};
        allocate.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
        allocate.commandPool = context_->command_pool();
        allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        allocate.commandBufferCount = 1;
        vk_check(vkAllocateCommandBuffers(context_->device(), &allocate, &commands_), "vkAllocateCommandBuffers");
        image_available_ = make_semaphore(context_->device());
        VkFenceCreateInfo fence{};
        fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
        fence.flags = VK_FENCE_CREATE_SIGNALED_BIT;
        vk_check(vkCreateFence(context_->device(), &fence, nullptr, &frame_done_), "vkCreateFence");
        create_swapchain();
    } catch (...) {
        destroy();
        throw;
    }
}

DisplayWindow::~DisplayWindow() { destroy(); }

void DisplayWindow::destroy() {
    if (context_) {
        VkDevice device = context_->device();
        vkDeviceWaitIdle(device);
        destroy_swapchain();
        destroy_overlay_pipeline();
        staging_buffer_.reset();
        staging_image_.reset();
        if (frame_done_ != VK_NULL_HANDLE) vkDestroyFence(device, frame_done_, nullptr);
        if (image_available_ != VK_NULL_HANDLE) vkDestroySemaphore(device, image_available_, nullptr);
        if (commands_ != VK_NULL_HANDLE) vkFreeCommandBuffers(device, context_->command_pool(), 1, &commands_);
        if (surface_ != VK_NULL_HANDLE) vkDestroySurfaceKHR(context_->instance(), surface_, nullptr);
        frame_done_ = VK_NULL_HANDLE;
        image_available_ = VK_NULL_HANDLE;
        commands_ = VK_NULL_HANDLE;
        surface_ = VK_NULL_HANDLE;
        context_.reset();
    }
    if (window_ != nullptr) glfwDestroyWindow(window_);
    window_ = nullptr;
    glfwTerminate();
}

void DisplayWindow::create_swapchain() {
    VkPhysicalDevice physical = context_->physical_device();
    VkSurfaceCapabilitiesKHR caps{};
    vk_check(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(physical, surface_, &caps),
             "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
    if ((caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT) == 0) {
        throw std::runtime_error("the window's swapchain images cannot be written by a transfer");
    }
    // Every surface supports colour attachment use (the Vulkan specification requires it).
    VkExtent2D extent = caps.currentExtent;
    if (extent.width == UINT32_MAX) {
        int w = 0, h = 0;
        glfwGetFramebufferSize(window_, &w, &h);
        extent.width = std::clamp(static_cast<uint32_t>(w), caps.minImageExtent.width, caps.maxImageExtent.width);
        extent.height = std::clamp(static_cast<uint32_t>(h), caps.minImageExtent.height, caps.maxImageExtent.height);
    }
    if (extent.width == 0 || extent.height == 0) return;  // minimized: nothing to show

    uint32_t count = 0;
    vk_check(vkGetPhysicalDeviceSurfaceFormatsKHR(physical, surface_, &count, nullptr), "vkGetPhysicalDeviceSurfaceFormatsKHR");
    std::vector<VkSurfaceFormatKHR> formats(count);
    vk_check(vkGetPhysicalDeviceSurfaceFormatsKHR(physical, surface_, &count, formats.data()),
             "vkGetPhysicalDeviceSurfaceFormatsKHR");
    // A UNORM format: the images are display-referred already, so no sRGB encoding on write.
    VkSurfaceFormatKHR chosen = formats.at(0);
    for (const VkSurfaceFormatKHR& f : formats) {
        if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) {
            chosen = f;
            break;
        }
    }
    auto swapchain = std::make_unique<Swapchain>();
    VkSwapchainCreateInfoKHR info{};
    info.sType = VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR;
    info.surface = surface_;
    info.minImageCount = caps.maxImageCount == 0 ? caps.minImageCount + 1 : std::min(caps.minImageCount + 1, caps.maxImageCount);
    info.imageFormat = chosen.format;
    info.imageColorSpace = chosen.colorSpace;
    info.imageExtent = extent;
    info.imageArrayLayers = 1;
    info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT;
    info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.preTransform = caps.currentTransform;
    info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    info.presentMode = VK_PRESENT_MODE_FIFO_KHR;  // always available
    info.clipped = VK_TRUE;
    vk_check(vkCreateSwapchainKHR(context_->device(), &info, nullptr, &swapchain->handle), "vkCreateSwapchainKHR");
    swapchain->format = chosen.format;
    swapchain->extent = extent;
    vk_check(vkGetSwapchainImagesKHR(context_->device(), swapchain->handle, &count, nullptr), "vkGetSwapchainImagesKHR");
    swapchain->images.resize(count);
    vk_check(vkGetSwapchainImagesKHR(context_->device(), swapchain->handle, &count, swapchain->images.data()),
             "vkGetSwapchainImagesKHR");
    for (uint32_t i = 0; i < count; ++i) swapchain->render_finished.push_back(make_semaphore(context_->device()));
    for (VkImage image : swapchain->images) {
        VkImageViewCreateInfo view{};
        view.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
        view.image = image;
        view.viewType = VK_IMAGE_VIEW_TYPE_2D;
        view.format = chosen.format;
        view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        VkImageView handle = VK_NULL_HANDLE;
        vk_check(vkCreateImageView(context_->device(), &view, nullptr, &handle), "vkCreateImageView (swapchain)");
        swapchain->views.push_back(handle);
    }
    swapchain_ = std::move(swapchain);
    if (!overlay_ || overlay_->format != chosen.format) create_overlay_pipeline(chosen.format);
}

void DisplayWindow::create_overlay_pipeline(VkFormat format) {
    destroy_overlay_pipeline();
    const VkDevice d = context_->device();
    auto o = std::make_unique<OverlayPipeline>();
    o->format = format;
    overlay_ = std::move(o);  // destroy_overlay_pipeline() frees whatever was made if this throws
    OverlayPipeline& p = *overlay_;
    const VkDescriptorSetLayoutBinding binding{0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo set_info{};
    set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    set_info.bindingCount = 1;
    set_info.pBindings = &binding;
    vk_check(vkCreateDescriptorSetLayout(d, &set_info, nullptr, &p.set_layout), "vkCreateDescriptorSetLayout (overlay)");
    const VkPushConstantRange push{VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(OverlayPanel)};
    VkPipelineLayoutCreateInfo layout_info{};
    layout_info.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    layout_info.setLayoutCount = 1;
    layout_info.pSetLayouts = &p.set_layout;
    layout_info.pushConstantRangeCount = 1;
    layout_info.pPushConstantRanges = &push;
    vk_check(vkCreatePipelineLayout(d, &layout_info, nullptr, &p.layout), "vkCreatePipelineLayout (overlay)");
    const VkDescriptorPoolSize pool_size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1};
    VkDescriptorPoolCreateInfo pool_info{};
    pool_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    pool_info.maxSets = 1;
    pool_info.poolSizeCount = 1;
    pool_info.pPoolSizes = &pool_size;
    vk_check(vkCreateDescriptorPool(d, &pool_info, nullptr, &p.pool), "vkCreateDescriptorPool (overlay)");
    VkDescriptorSetAllocateInfo allocate{};
    allocate.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    allocate.descriptorPool = p.pool;
    allocate.descriptorSetCount = 1;
    allocate.pSetLayouts = &p.set_layout;
    vk_check(vkAllocateDescriptorSets(d, &allocate, &p.set), "vkAllocateDescriptorSets (overlay)");

    GraphicsPipelineDesc desc;
    desc.vertex_shader = "fullscreen.vert";
    desc.fragment_shader = "overlay.frag";
    desc.colour_formats = {format};
    desc.blend_over = true;  // glyphs have alpha 1, the background less
    desc.layout = p.layout;
    p.pipeline = create_graphics_pipeline(*context_, desc);
}

void DisplayWindow::destroy_overlay_pipeline() {
    if (!overlay_) return;
    const VkDevice d = context_->device();
    if (overlay_->pipeline != VK_NULL_HANDLE) vkDestroyPipeline(d, overlay_->pipeline, nullptr);
    if (overlay_->pool != VK_NULL_HANDLE) vkDestroyDescriptorPool(d, overlay_->pool, nullptr);
    if (overlay_->layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(d, overlay_->layout, nullptr);
    if (overlay_->set_layout != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(d, overlay_->set_layout, nullptr);
    overlay_.reset();
}

std::pair<int, int> DisplayWindow::overlay_capacity() const {
    if (!swapchain_) return {0, 0};
    const int inner_w = static_cast<int>(swapchain_->extent.width) - 2 * (kOverlayMargin + kOverlayPadding);
    const int inner_h = static_cast<int>(swapchain_->extent.height) - 2 * (kOverlayMargin + kOverlayPadding);
    return {std::max(0, inner_w / overlay_font::kCellWidth), std::max(0, inner_h / overlay_font::kCellHeight)};
}

bool DisplayWindow::upload_overlay(const OverlayGrid& overlay) {
    if (overlay.empty() || !overlay_) return false;
    const auto [columns, rows] = overlay_capacity();
    if (overlay.columns > columns || overlay.rows > rows) return false;  // laid out for a larger window: next frame
    if (overlay.palette.size() > kMaxOverlayColours ||
        overlay.cells.size() != static_cast<size_t>(overlay.columns) * static_cast<size_t>(overlay.rows)) {
        throw std::invalid_argument("an overlay grid whose cells or palette do not match its size");
    }
    const VkDeviceSize bytes = sizeof(uint32_t) * (static_cast<VkDeviceSize>(kCellsOffset) + overlay.cells.size());
    OverlayPipeline& p = *overlay_;
    if (p.words.size() < bytes) {
        p.words = VulkanBuffer(*context_, std::max<VkDeviceSize>(bytes, 4096), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        const VkDescriptorBufferInfo buffer{p.words.buffer(), 0, VK_WHOLE_SIZE};
        VkWriteDescriptorSet write{};
        write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        write.dstSet = p.set;
        write.dstBinding = 0;
        write.descriptorCount = 1;
        write.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        write.pBufferInfo = &buffer;
        vkUpdateDescriptorSets(context_->device(), 1, &write, 0, nullptr);
    }
    auto* words = static_cast<uint32_t*>(p.words.mapped());
    std::copy(overlay_font::kWords.begin(), overlay_font::kWords.end(), words);
    for (size_t i = 0; i < overlay.palette.size(); ++i) {
        for (int c = 0; c < kChannels; ++c) {
            words[kPaletteOffset + 3 * i + static_cast<size_t>(c)] = std::bit_cast<uint32_t>(static_cast<float>(overlay.palette[i][c]));
        }
    }
    std::copy(overlay.cells.begin(), overlay.cells.end(), words + kCellsOffset);
    p.words.flush();
    return true;
}

void DisplayWindow::record_overlay(VkCommandBuffer cmd, uint32_t image_index, const OverlayGrid& overlay) {
    VkRenderingAttachmentInfo attachment{};
    attachment.sType = VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO;
    attachment.imageView = swapchain_->views[image_index];
    attachment.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    attachment.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
    attachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    VkRenderingInfo rendering{};
    rendering.sType = VK_STRUCTURE_TYPE_RENDERING_INFO;
    rendering.renderArea = {{0, 0}, swapchain_->extent};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachments = &attachment;
    vkCmdBeginRendering(cmd, &rendering);
    const int width = 2 * kOverlayPadding + overlay.columns * overlay_font::kCellWidth;
    const int height = 2 * kOverlayPadding + overlay.rows * overlay_font::kCellHeight;
    const VkViewport viewport{static_cast<float>(kOverlayMargin), static_cast<float>(kOverlayMargin),
                              static_cast<float>(width), static_cast<float>(height), 0.0f, 1.0f};
    const VkRect2D scissor{{kOverlayMargin, kOverlayMargin}, {static_cast<uint32_t>(width), static_cast<uint32_t>(height)}};
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, overlay_->pipeline);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, overlay_->layout, 0, 1, &overlay_->set, 0, nullptr);
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    const OverlayPanel panel{{kOverlayMargin, kOverlayMargin}, {overlay.columns, overlay.rows}, kPaletteOffset,
                             kCellsOffset, kOverlayPadding, overlay_font::kFirstGlyph};
    vkCmdPushConstants(cmd, overlay_->layout, VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof panel, &panel);
    vkCmdDraw(cmd, 3, 1, 0, 0);
    vkCmdEndRendering(cmd);
}

void DisplayWindow::destroy_swapchain() {
    if (!swapchain_) return;
    for (VkImageView v : swapchain_->views) vkDestroyImageView(context_->device(), v, nullptr);
    for (VkSemaphore s : swapchain_->render_finished) vkDestroySemaphore(context_->device(), s, nullptr);
    if (swapchain_->handle != VK_NULL_HANDLE) vkDestroySwapchainKHR(context_->device(), swapchain_->handle, nullptr);
    swapchain_.reset();
}

bool DisplayWindow::should_close() const { return glfwWindowShouldClose(window_) == GLFW_TRUE; }

void DisplayWindow::set_title(const std::string& title) { glfwSetWindowTitle(window_, title.c_str()); }

std::vector<int> DisplayWindow::poll_keys() {
    glfwPollEvents();
    std::vector<int> keys;
    keys.swap(keys_);
    return keys;
}

void DisplayWindow::on_key(GLFWwindow* window, int key, int, int action, int) {
    if (action != GLFW_PRESS) return;
    auto* self = static_cast<DisplayWindow*>(glfwGetWindowUserPointer(window));
    self->keys_.push_back(key);
}

void DisplayWindow::on_resize(GLFWwindow* window, int, int) {
    static_cast<DisplayWindow*>(glfwGetWindowUserPointer(window))->resized_ = true;
}

void DisplayWindow::present(const Image& image, const OverlayGrid& overlay) {
    VkDevice device = context_->device();
    if (resized_ || !swapchain_) {
        vk_check(vkWaitForFences(device, 1, &frame_done_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
        vkDeviceWaitIdle(device);
        destroy_swapchain();
        create_swapchain();
        resized_ = false;
        if (!swapchain_) return;
    }
    const auto w = static_cast<uint32_t>(image.width), h = static_cast<uint32_t>(image.height);
    vk_check(vkWaitForFences(device, 1, &frame_done_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    if (staging_image_.width() != w || staging_image_.height() != h) {
        // SAMPLED only because a VulkanImage always carries a view; the display only blits it.
        staging_image_ = VulkanImage(*context_, w, h, 1, VK_FORMAT_R8G8B8A8_UNORM,
                                     VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT |
                                         VK_IMAGE_USAGE_SAMPLED_BIT,
                                     VK_IMAGE_ASPECT_COLOR_BIT);
        staging_buffer_ = VulkanBuffer(*context_, VkDeviceSize{w} * h * 4, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    }
    auto* bytes = static_cast<uint8_t*>(staging_buffer_.mapped());
    for (size_t i = 0; i < image.pixels.size(); ++i) {
        for (int c = 0; c < kChannels; ++c) {
            const float v = image.pixels[i][c];
            bytes[4 * i + static_cast<size_t>(c)] = static_cast<uint8_t>(v > 0.0f ? std::lround(std::min(v, 1.0f) * 255.0f) : 0);
        }
        bytes[4 * i + 3] = 255;
    }
    staging_buffer_.flush();
    const bool with_overlay = upload_overlay(overlay);

    uint32_t index = 0;
    const VkResult acquired = vkAcquireNextImageKHR(device, swapchain_->handle, UINT64_MAX, image_available_, VK_NULL_HANDLE, &index);
    if (acquired == VK_ERROR_OUT_OF_DATE_KHR) {
        resized_ = true;  // nothing was submitted: the fence stays signalled
        return;
    }
    if (acquired != VK_SUBOPTIMAL_KHR) vk_check(acquired, "vkAcquireNextImageKHR");
    vk_check(vkResetFences(device, 1, &frame_done_), "vkResetFences");

    const VkImage target = swapchain_->images[index];
    const VkExtent2D extent = swapchain_->extent;
    vk_check(vkResetCommandBuffer(commands_, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(commands_, &begin), "vkBeginCommandBuffer");
    constexpr VkPipelineStageFlags2 transfer = VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT;
    image_barrier(commands_, staging_image_.image(), VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_PIPELINE_STAGE_2_NONE, 0,
                  transfer, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {w, h, 1};
    vkCmdCopyBufferToImage(commands_, staging_buffer_.buffer(), staging_image_.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                           1, &copy);
    image_barrier(commands_, staging_image_.image(), VK_IMAGE_ASPECT_COLOR_BIT, 1, transfer,
                  VK_ACCESS_2_TRANSFER_WRITE_BIT, transfer, VK_ACCESS_2_TRANSFER_READ_BIT,
                  VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    image_barrier(commands_, target, VK_IMAGE_ASPECT_COLOR_BIT, 1, transfer, 0, transfer,
                  VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    const VkClearColorValue background{{0.12f, 0.12f, 0.12f, 1.0f}};
    const VkImageSubresourceRange whole{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdClearColorImage(commands_, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &background, 1, &whole);
    image_barrier(commands_, target, VK_IMAGE_ASPECT_COLOR_BIT, 1, transfer, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                  transfer, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                  VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    // The largest whole scale that fits (or a shrink when the window is smaller), centred.
    double scale = std::min(static_cast<double>(extent.width) / w, static_cast<double>(extent.height) / h);
    if (scale >= 1.0) scale = std::floor(scale);
    const auto dst_w = static_cast<int32_t>(std::max(1.0, std::round(w * scale)));
    const auto dst_h = static_cast<int32_t>(std::max(1.0, std::round(h * scale)));
    const int32_t x0 = (static_cast<int32_t>(extent.width) - dst_w) / 2, y0 = (static_cast<int32_t>(extent.height) - dst_h) / 2;
    VkImageBlit blit{};
    blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.srcOffsets[1] = {static_cast<int32_t>(w), static_cast<int32_t>(h), 1};
    blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.dstOffsets[0] = {x0, y0, 0};
    blit.dstOffsets[1] = {x0 + dst_w, y0 + dst_h, 1};
    vkCmdBlitImage(commands_, staging_image_.image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target,
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_NEAREST);
    if (with_overlay) {
        constexpr VkPipelineStageFlags2 output = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;
        image_barrier(commands_, target, VK_IMAGE_ASPECT_COLOR_BIT, 1, transfer, VK_ACCESS_2_TRANSFER_WRITE_BIT, output,
                      VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                      VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
        record_overlay(commands_, index, overlay);
        image_barrier(commands_, target, VK_IMAGE_ASPECT_COLOR_BIT, 1, output, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                      VK_PIPELINE_STAGE_2_NONE, 0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
    } else {
        image_barrier(commands_, target, VK_IMAGE_ASPECT_COLOR_BIT, 1, transfer, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                      VK_PIPELINE_STAGE_2_NONE, 0, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                      VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
    }
    vk_check(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");

    VkSemaphore finished = swapchain_->render_finished[index];
    VkSemaphoreSubmitInfo wait{};
    wait.sType = VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO;
    wait.semaphore = image_available_;
    wait.stageMask = transfer;
    VkSemaphoreSubmitInfo signal{};
    signal.sType = VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO;
    signal.semaphore = finished;
    signal.stageMask = VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT;
    VkCommandBufferSubmitInfo command_info{};
    command_info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO;
    command_info.commandBuffer = commands_;
    VkSubmitInfo2 submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO_2;
    submit.waitSemaphoreInfoCount = 1;
    submit.pWaitSemaphoreInfos = &wait;
    submit.commandBufferInfoCount = 1;
    submit.pCommandBufferInfos = &command_info;
    submit.signalSemaphoreInfoCount = 1;
    submit.pSignalSemaphoreInfos = &signal;
    vk_check(vkQueueSubmit2(context_->queue(), 1, &submit, frame_done_), "vkQueueSubmit2");

    VkPresentInfoKHR present_info{};
    present_info.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR;
    present_info.waitSemaphoreCount = 1;
    present_info.pWaitSemaphores = &finished;
    present_info.swapchainCount = 1;
    present_info.pSwapchains = &swapchain_->handle;
    present_info.pImageIndices = &index;
    const VkResult presented = vkQueuePresentKHR(context_->queue(), &present_info);
    if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR) {
        resized_ = true;
    } else {
        vk_check(presented, "vkQueuePresentKHR");
    }
    ++frames_;
}

}  // namespace hab

#include "cli/display_window.hpp"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace hab {

struct DisplayWindow::Swapchain {
    VkSwapchainKHR handle = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkExtent2D extent{};
    std::vector<VkImage> images;
    std::vector<VkSemaphore> render_finished;  // one per image: presentation may still hold one
};

namespace {

std::string glfw_error() {
    const char* description = nullptr;
    glfwGetError(&description);
    return description != nullptr ? description : "no reason given";
}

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
    info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT;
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
    swapchain_ = std::move(swapchain);
}

void DisplayWindow::destroy_swapchain() {
    if (!swapchain_) return;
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

void DisplayWindow::present(const Image& image) {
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
    image_barrier(commands_, target, VK_IMAGE_ASPECT_COLOR_BIT, 1, transfer, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_NONE, 0, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                  VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
    vk_check(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");

    VkSemaphore finished = swapchain_->render_finished[index];
    VkSemaphoreSubmitInfo wait{};
    wait.sType = VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO;
    wait.semaphore = image_available_;
    wait.stageMask = transfer;
    VkSemaphoreSubmitInfo signal{};
    signal.sType = VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO;
    signal.semaphore = finished;
    signal.stageMask = transfer;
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

#pragma once
// The progressive display: a GLFW window with a Vulkan swapchain (lavapipe under X11 and Xvfb
// included). Each frame uploads an 8-bit image to a staging image and blits it, scaled to fit
// and centred, into the swapchain image; the overlay (cli/overlay.hpp), when there is one, is
// drawn over it by the window's one graphics pipeline (shaders/overlay.frag) in a dynamic
// rendering.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cli/overlay.hpp"
#include "hw_model/image.hpp"
#include "raster/vulkan_context.hpp"

struct GLFWwindow;

namespace hab {

class DisplayWindow {
public:
    // Opens a window of `width` x `height` screen pixels. Throws std::runtime_error saying so
    // when there is no display (DISPLAY unset, no X server) or no device can present to it.
    DisplayWindow(const std::string& title, int width, int height, const VulkanContextOptions& options);
    ~DisplayWindow();
    DisplayWindow(const DisplayWindow&) = delete;
    DisplayWindow& operator=(const DisplayWindow&) = delete;

    bool should_close() const;
    void set_title(const std::string& title);
    // Processes window events (without blocking) and returns the keys pressed since the last
    // call (GLFW key codes).
    std::vector<int> poll_keys();
    // Shows a display-referred image (channels in [0, 1], written as they are), scaled by the
    // largest factor that fits, nearest-neighbour, centred on a dark background. Recreates the
    // swapchain after a resize; does nothing while the window is minimized. A non-empty
    // overlay is drawn over the image's top-left corner, as many of its cells as fit.
    void present(const Image& image, const OverlayGrid& overlay = {});
    // The overlay cells that fit this window now (the caller lays its lines out in them).
    std::pair<int, int> overlay_capacity() const;
    uint64_t frames_presented() const { return frames_; }
    const VulkanContext& context() const { return *context_; }

private:
    struct Swapchain;
    GLFWwindow* window_ = nullptr;
    std::unique_ptr<VulkanContext> context_;
    VkSurfaceKHR surface_ = VK_NULL_HANDLE;
    std::unique_ptr<Swapchain> swapchain_;
    VkCommandBuffer commands_ = VK_NULL_HANDLE;
    VkSemaphore image_available_ = VK_NULL_HANDLE;
    VkSemaphore render_finished_ = VK_NULL_HANDLE;
    VkFence frame_done_ = VK_NULL_HANDLE;
    VulkanBuffer staging_buffer_;
    VulkanImage staging_image_;
    struct OverlayPipeline;
    std::unique_ptr<OverlayPipeline> overlay_;
    std::vector<int> keys_;
    bool resized_ = false;
    uint64_t frames_ = 0;

    void create_swapchain();
    void create_overlay_pipeline(VkFormat format);
    void destroy_overlay_pipeline();
    // Writes the overlay's words; returns false when there is nothing to draw.
    bool upload_overlay(const OverlayGrid& overlay);
    void record_overlay(VkCommandBuffer cmd, uint32_t image_index, const OverlayGrid& overlay);
    void destroy_swapchain();
    void destroy();
    static void on_key(GLFWwindow* window, int key, int scancode, int action, int mods);
    static void on_resize(GLFWwindow* window, int width, int height);
};

}  // namespace hab

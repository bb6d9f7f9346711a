#pragma once
// A headless Vulkan 1.3 context: instance (with the Khronos validation layer and a debug
// messenger that records every warning and error when asked), one physical device (a discrete
// or integrated GPU when present, else the first suitable one: Mesa's lavapipe on a machine
// without a GPU), one graphics queue, a command pool. Nothing happens before the constructor
// runs, so creating no context costs nothing (CTest's discovery runs the test binaries).
//
// Every failure is a std::runtime_error naming what failed.
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

namespace hab {

// Throws std::runtime_error("<what>: <VkResult name>") unless result is VK_SUCCESS.
void vk_check(VkResult result, const char* what);
const char* vk_result_name(VkResult result);

// One image memory barrier (synchronization2) over mip level 0 and layers [0, layers).
void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, uint32_t layers,
                   VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage,
                   VkAccessFlags2 dst_access, VkImageLayout old_layout, VkImageLayout new_layout);

struct VulkanDeviceInfo {
    uint32_t index = 0;  // the order vkEnumeratePhysicalDevices gives, what --device N chooses
    std::string name;
    std::string type;  // "discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other"
    uint32_t api_version = 0;
    bool suitable = false;  // Vulkan 1.3 with dynamic rendering, synchronization2, graphics
    std::string unsuitable_because;
};

struct VulkanContextOptions {
    int device = -1;          // -1: choose (discrete > integrated > the first suitable one)
    bool validation = false;  // also on when the environment has HAB_VULKAN_VALIDATION=1
    std::vector<std::string> instance_extensions;  // e.g. what a window surface needs
    std::vector<std::string> device_extensions;    // e.g. VK_KHR_swapchain
};

class VulkanContext {
public:
    explicit VulkanContext(const VulkanContextOptions& options = {});
    ~VulkanContext();
    VulkanContext(const VulkanContext&) = delete;
    VulkanContext& operator=(const VulkanContext&) = delete;

    // Every physical device, suitable or not (creates and destroys its own instance).
    static std::vector<VulkanDeviceInfo> list_devices();

    VkInstance instance() const { return instance_; }
    VkPhysicalDevice physical_device() const { return physical_device_; }
    VkDevice device() const { return device_; }
    VkQueue queue() const { return queue_; }
    uint32_t queue_family() const { return queue_family_; }
    VkCommandPool command_pool() const { return command_pool_; }
    const VulkanDeviceInfo& device_info() const { return device_info_; }
    const VkPhysicalDeviceLimits& limits() const { return limits_; }

    bool validation_enabled() const { return messenger_ != VK_NULL_HANDLE; }
    // The validation warnings and errors recorded so far ("[error] …", "[warning] …").
    std::vector<std::string> validation_messages() const;

    // A memory type in `type_bits` with all of `required`; with `preferred` too when one has.
    uint32_t memory_type(uint32_t type_bits, VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred = 0) const;

    void record_message(std::string message);

private:
    VkInstance instance_ = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    uint32_t queue_family_ = 0;
    VkCommandPool command_pool_ = VK_NULL_HANDLE;
    VulkanDeviceInfo device_info_;
    VkPhysicalDeviceLimits limits_{};
    VkPhysicalDeviceMemoryProperties memory_{};

    mutable std::mutex messages_mutex_;
    std::vector<std::string> messages_;

    void destroy();
};

// A buffer with its own memory; host-visible ones stay mapped for their lifetime.
class VulkanBuffer {
public:
    VulkanBuffer() = default;
    VulkanBuffer(const VulkanContext& context, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible);
    ~VulkanBuffer() { reset(); }
    VulkanBuffer(VulkanBuffer&& other) noexcept { *this = std::move(other); }
    VulkanBuffer& operator=(VulkanBuffer&& other) noexcept;

    VkBuffer buffer() const { return buffer_; }
    VkDeviceSize size() const { return size_; }
    void* mapped() const { return mapped_; }
    // Makes host writes visible to the device / device writes visible to the host (no-ops on
    // coherent memory).
    void flush() const;
    void invalidate() const;
    void reset();

private:
    VkDevice device_ = VK_NULL_HANDLE;
    VkBuffer buffer_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    VkDeviceSize size_ = 0;
    void* mapped_ = nullptr;
    bool coherent_ = true;
};

// A 2D (array) image in device memory with one view over all its layers and, for an array,
// one view per layer. `array` makes a one-layer image an array too (its shaders index layers).
class VulkanImage {
public:
    VulkanImage() = default;
    VulkanImage(const VulkanContext& context, uint32_t width, uint32_t height, uint32_t layers, VkFormat format,
                VkImageUsageFlags usage, VkImageAspectFlags aspect, bool array = false);
    ~VulkanImage() { reset(); }
    VulkanImage(VulkanImage&& other) noexcept { *this = std::move(other); }
    VulkanImage& operator=(VulkanImage&& other) noexcept;

    VkImage image() const { return image_; }
    VkImageView view() const { return view_; }
    VkImageView layer_view(uint32_t layer) const { return layer_views_.at(layer); }
    uint32_t width() const { return width_; }
    uint32_t height() const { return height_; }
    uint32_t layers() const { return layers_; }
    VkImageAspectFlags aspect() const { return aspect_; }
    void reset();

private:
    VkDevice device_ = VK_NULL_HANDLE;
    VkImage image_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    VkImageView view_ = VK_NULL_HANDLE;
    std::vector<VkImageView> layer_views_;
    uint32_t width_ = 0, height_ = 0, layers_ = 0;
    VkImageAspectFlags aspect_ = 0;
};

}  // namespace hab

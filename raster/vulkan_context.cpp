#include "raster/vulkan_context.hpp"

#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace hab {

const char* vk_result_name(VkResult result) {
    switch (result) {
        case VK_SUCCESS: return "VK_SUCCESS";
        case VK_NOT_READY: return "VK_NOT_READY";
        case VK_TIMEOUT: return "VK_TIMEOUT";
        case VK_INCOMPLETE: return "VK_INCOMPLETE";
        case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY (out of host memory)";
        case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY (out of device memory)";
        case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
        case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
        case VK_ERROR_MEMORY_MAP_FAILED: return "VK_ERROR_MEMORY_MAP_FAILED";
        case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
        case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
        case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
        case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER (no Vulkan driver)";
        case VK_ERROR_TOO_MANY_OBJECTS: return "VK_ERROR_TOO_MANY_OBJECTS";
        case VK_ERROR_FORMAT_NOT_SUPPORTED: return "VK_ERROR_FORMAT_NOT_SUPPORTED";
        case VK_ERROR_INVALID_SHADER_NV: return "VK_ERROR_INVALID_SHADER_NV (shader failed to load)";
        default: return "VkResult error";
    }
}

void vk_check(VkResult result, const char* what) {
    if (result != VK_SUCCESS) {
        throw std::runtime_error(std::string("Vulkan: ") + what + " failed: " + vk_result_name(result) + " (" +
                                 std::to_string(static_cast<int>(result)) + ")");
    }
}

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

#if defined(__SANITIZE_ADDRESS__)
// Under AddressSanitizer: the Vulkan loader unloads the driver and the layers when the last
// instance goes, after which LeakSanitizer no longer sees their globals and reports the
// allocations those still pointed to as leaks. Seen with Mesa 22.3.6-1+deb12u2 (lavapipe) and
// libvulkan1 1.3.239.0-1: 128 bytes allocated once (under pthread_once) by
// vkEnumeratePhysicalDevices, still referenced from lavapipe's globals; the earlier
// 22.3.6-1+deb12u1 showed 2 x 56 bytes per device. Pinning every library loaded once the
// instance exists (RTLD_NODELETE) keeps them mapped, on every path that follows, refusals
// included, so only real leaks are reported: hab's own allocations live in hab's modules,
// which are never unloaded anyway. Not compiled outside sanitizer builds.
int pin_library(struct dl_phdr_info* info, size_t, void*) {
    if (info->dlpi_name != nullptr && info->dlpi_name[0] != '\0') {
        dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
    }
    return 0;
}
void pin_loaded_libraries() { dl_iterate_phdr(&pin_library, nullptr); }
#else
void pin_loaded_libraries() {}
#endif

bool env_validation() {
    const char* v = std::getenv("HAB_VULKAN_VALIDATION");
    return v != nullptr && std::strcmp(v, "1") == 0;
}

VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT, const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void* user) {
    const bool error = (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) != 0;
    static_cast<VulkanContext*>(user)->record_message(std::string(error ? "[error] " : "[warning] ") +
                                                      (data && data->pMessage ? data->pMessage : "(no message)"));
    return VK_FALSE;
}

VkInstance create_instance(bool validation, const VkDebugUtilsMessengerCreateInfoEXT* messenger_info,
                           const std::vector<std::string>& extra_extensions = {}) {
    VkApplicationInfo app{};
    app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
    app.pApplicationName = "hab";
    app.applicationVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
    app.pEngineName = "hab";
    app.apiVersion = VK_API_VERSION_1_3;

    std::vector<const char*> layers;
    std::vector<const char*> extensions;
    if (validation) {
        uint32_t count = 0;
        vk_check(vkEnumerateInstanceLayerProperties(&count, nullptr), "vkEnumerateInstanceLayerProperties");
        std::vector<VkLayerProperties> available(count);
        vk_check(vkEnumerateInstanceLayerProperties(&count, available.data()), "vkEnumerateInstanceLayerProperties");
        const bool found = std::any_of(available.begin(), available.end(), [](const VkLayerProperties& p) {
            return std::strcmp(p.layerName, kValidationLayer) == 0;
        });
        if (!found) {
            throw std::runtime_error(std::string("Vulkan: validation was requested but the layer ") + kValidationLayer +
                                     " is not installed (Debian: vulkan-validationlayers)");
        }
        layers.push_back(kValidationLayer);
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    }
    for (const std::string& e : extra_extensions) extensions.push_back(e.c_str());
    VkInstanceCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
    info.pNext = messenger_info;  // also reports problems of vkCreateInstance itself
    info.pApplicationInfo = &app;
    info.enabledLayerCount = static_cast<uint32_t>(layers.size());
    info.ppEnabledLayerNames = layers.data();
    info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    VkInstance instance = VK_NULL_HANDLE;
    const VkResult result = vkCreateInstance(&info, nullptr, &instance);
    if (result == VK_ERROR_INCOMPATIBLE_DRIVER) {
        throw std::runtime_error("Vulkan: no Vulkan 1.3 driver found (install Mesa's lavapipe: mesa-vulkan-drivers)");
    }
    vk_check(result, "vkCreateInstance");
    pin_loaded_libraries();  // the loader has loaded the drivers and layers by now
    return instance;
}

std::string device_type_name(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
        default: return "other";
    }
}

int graphics_family(VkPhysicalDevice device) {
    uint32_t count = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    for (uint32_t i = 0; i < count; ++i) {
        if ((families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) != 0) return static_cast<int>(i);
    }
    return -1;
}

VulkanDeviceInfo describe(VkPhysicalDevice device, uint32_t index) {
    VkPhysicalDeviceProperties props{};
    vkGetPhysicalDeviceProperties(device, &props);
    VulkanDeviceInfo info;
    info.index = index;
    info.name = props.deviceName;
    info.type = device_type_name(props.deviceType);
    info.api_version = props.apiVersion;
    if (props.apiVersion < VK_API_VERSION_1_3) {
        info.unsuitable_because = "Vulkan below 1.3";
        return info;
    }
    VkPhysicalDeviceVulkan12Features f12{};
    f12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
    VkPhysicalDeviceVulkan13Features f13{};
    f13.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES;
    f13.pNext = &f12;
    VkPhysicalDeviceFeatures2 features{};
    features.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
    features.pNext = &f13;
    vkGetPhysicalDeviceFeatures2(device, &features);
    if (!f13.dynamicRendering) info.unsuitable_because = "no dynamic rendering";
    else if (!f12.shaderOutputLayer) info.unsuitable_because = "no shaderOutputLayer (layered shadow passes)";
    else if (!features.features.shaderClipDistance) info.unsuitable_because = "no shader clip distance";
    else if (!f13.synchronization2) info.unsuitable_because = "no synchronization2";
    else if (graphics_family(device) < 0) info.unsuitable_because = "no graphics queue";
    else info.suitable = true;
    return info;
}

int type_rank(const std::string& type) {
    if (type == "discrete GPU") return 0;
    if (type == "integrated GPU") return 1;
    return 2;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance instance) {
    uint32_t count = 0;
    vk_check(vkEnumeratePhysicalDevices(instance, &count, nullptr), "vkEnumeratePhysicalDevices");
    std::vector<VkPhysicalDevice> devices(count);
    vk_check(vkEnumeratePhysicalDevices(instance, &count, devices.data()), "vkEnumeratePhysicalDevices");
    return devices;
}

}  // namespace

std::vector<VulkanDeviceInfo> VulkanContext::list_devices() {
    VkInstance instance = create_instance(false, nullptr);
    std::vector<VulkanDeviceInfo> out;
    try {
        const auto devices = physical_devices(instance);
        for (uint32_t i = 0; i < devices.size(); ++i) out.push_back(describe(devices[i], i));
    } catch (...) {
        vkDestroyInstance(instance, nullptr);
        throw;
    }
    vkDestroyInstance(instance, nullptr);
    return out;
}

VulkanContext::VulkanContext(const VulkanContextOptions& options) {
    try {
        const bool validation = options.validation || env_validation();
        VkDebugUtilsMessengerCreateInfoEXT messenger_info{};
        messenger_info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
        messenger_info.messageSeverity =
            VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
        messenger_info.pfnUserCallback = &debug_callback;
        messenger_info.pUserData = this;
        instance_ = create_instance(validation, validation ? &messenger_info : nullptr, options.instance_extensions);
        if (validation) {
            const auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
                vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
            if (create == nullptr) throw std::runtime_error("Vulkan: vkCreateDebugUtilsMessengerEXT is missing");
            vk_check(create(instance_, &messenger_info, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
        }

        const auto devices = physical_devices(instance_);
        if (devices.empty()) {
            throw std::runtime_error("Vulkan: no physical device (install Mesa's lavapipe: mesa-vulkan-drivers)");
        }
        std::vector<VulkanDeviceInfo> infos;
        for (uint32_t i = 0; i < devices.size(); ++i) infos.push_back(describe(devices[i], i));
        int chosen = -1;
        if (options.device >= 0) {
            if (static_cast<size_t>(options.device) >= devices.size()) {
                throw std::runtime_error("Vulkan: device " + std::to_string(options.device) + " does not exist (there are " +
                                         std::to_string(devices.size()) + "; `--device list` lists them)");
            }
            const VulkanDeviceInfo& info = infos[static_cast<size_t>(options.device)];
            if (!info.suitable) {
                throw std::runtime_error("Vulkan: device " + std::to_string(options.device) + " (" + info.name +
                                         ") cannot run hab: " + info.unsuitable_because);
            }
            chosen = options.device;
        } else {
            for (const VulkanDeviceInfo& info : infos) {
                if (!info.suitable) continue;
                if (chosen < 0 || type_rank(info.type) < type_rank(infos[static_cast<size_t>(chosen)].type)) {
                    chosen = static_cast<int>(info.index);
                }
            }
            if (chosen < 0) {
                std::string why;
                for (const VulkanDeviceInfo& info : infos) why += "; " + info.name + ": " + info.unsuitable_because;
                throw std::runtime_error("Vulkan: no device supports Vulkan 1.3 with dynamic rendering" + why);
            }
        }
        physical_device_ = devices[static_cast<size_t>(chosen)];
        device_info_ = infos[static_cast<size_t>(chosen)];
        VkPhysicalDeviceProperties props{};
        vkGetPhysicalDeviceProperties(physical_device_, &props);
        limits_ = props.limits;
        vkGetPhysicalDeviceMemoryProperties(physical_device_, &memory_);
        queue_family_ = static_cast<uint32_t>(graphics_family(physical_device_));

        const float priority = 1.0f;
        VkDeviceQueueCreateInfo queue_info{};
        queue_info.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
        queue_info.queueFamilyIndex = queue_family_;
        queue_info.queueCount = 1;
        queue_info.pQueuePriorities = &priority;
        VkPhysicalDeviceVulkan12Features f12{};
        f12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
        f12.shaderOutputLayer = VK_TRUE;  // the shadow pass renders a batch's cubes into their layers at once
        VkPhysicalDeviceVulkan13Features f13{};
        f13.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES;
        f13.pNext = &f12;
        f13.dynamicRendering = VK_TRUE;
        f13.synchronization2 = VK_TRUE;
        VkPhysicalDeviceFeatures2 features{};
        features.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
        features.pNext = &f13;
        features.features.shaderClipDistance = VK_TRUE;  // the shadow pass clips at the light's plane
        VkDeviceCreateInfo device_create{};
        device_create.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
        device_create.pNext = &features;
        device_create.queueCreateInfoCount = 1;
        device_create.pQueueCreateInfos = &queue_info;
        std::vector<const char*> device_extensions;
        for (const std::string& e : options.device_extensions) device_extensions.push_back(e.c_str());
        device_create.enabledExtensionCount = static_cast<uint32_t>(device_extensions.size());
        device_create.ppEnabledExtensionNames = device_extensions.data();
        vk_check(vkCreateDevice(physical_device_, &device_create, nullptr, &device_), "vkCreateDevice");
        vkGetDeviceQueue(device_, queue_family_, 0, &queue_);

        VkCommandPoolCreateInfo pool_info{};

        pool_info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
        pool_info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        pool_info.queueFamilyIndex = queue_family_;
        vk_check(vkCreateCommandPool(device_, &pool_info, nullptr, &command_pool_), "vkCreateCommandPool");
    } catch (...) {
        destroy();
        throw;
    }
}

VulkanContext::~VulkanContext() { destroy(); }

void VulkanContext::destroy() {
    if (device_ != VK_NULL_HANDLE) {
        vkDeviceWaitIdle(device_);
        if (command_pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device_, command_pool_, nullptr);
        vkDestroyDevice(device_, nullptr);
    }
    command_pool_ = VK_NULL_HANDLE;
    device_ = VK_NULL_HANDLE;
    if (messenger_ != VK_NULL_HANDLE) {
        const auto destroy_messenger = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy_messenger != nullptr) destroy_messenger(instance_, messenger_, nullptr);
        messenger_ = VK_NULL_HANDLE;
    }
    if (instance_ != VK_NULL_HANDLE) vkDestroyInstance(instance_, nullptr);
    instance_ = VK_NULL_HANDLE;
}

std::vector<std::string> VulkanContext::validation_messages() const {
    std::lock_guard<std::mutex> lock(messages_mutex_);
    return messages_;
}

void VulkanContext::record_message(std::string message) {
    std::lock_guard<std::mutex> lock(messages_mutex_);
    messages_.push_back(std::move(message));
}

uint32_t VulkanContext::memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                                    VkMemoryPropertyFlags preferred) const {
    for (int pass = 0; pass < 2; ++pass) {
        const VkMemoryPropertyFlags want = pass == 0 ? required | preferred : required;
        for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
            if ((type_bits & (1u << i)) != 0 && (memory_.memoryTypes[i].propertyFlags & want) == want) return i;
        }
    }
    throw std::runtime_error("Vulkan: no memory type with the required properties");
}

// --- VulkanBuffer ---------------------------------------------------------------------------

VulkanBuffer::VulkanBuffer(const VulkanContext& context, VkDeviceSize size, VkBufferUsageFlags usage,
                           bool host_visible)
    : device_(context.device()), size_(size) {
    try {
        VkBufferCreateInfo info{};
        info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
        info.size = size;
        info.usage = usage;
        info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
        vk_check(vkCreateBuffer(device_, &info, nullptr, &buffer_), "vkCreateBuffer");
        VkMemoryRequirements req{};
        vkGetBufferMemoryRequirements(device_, buffer_, &req);
        const VkMemoryPropertyFlags required =
            host_visible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
        const VkMemoryPropertyFlags preferred =
            host_visible ? VK_MEMORY_PROPERTY_HOST_CACHED_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT : 0;
        const uint32_t type = context.memory_type(req.memoryTypeBits, required, preferred);
        VkMemoryAllocateInfo alloc{};
        alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
        alloc.allocationSize = req.size;
        alloc.memoryTypeIndex = type;
        vk_check(vkAllocateMemory(device_, &alloc, nullptr, &memory_), "vkAllocateMemory (buffer)");
        vk_check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
        if (host_visible) {
            vk_check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
            VkPhysicalDeviceMemoryProperties props{};
            vkGetPhysicalDeviceMemoryProperties(context.physical_device(), &props);
            coherent_ = (props.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
        }
    } catch (...) {
        reset();
        throw;
    }
}

VulkanBuffer& VulkanBuffer::operator=(VulkanBuffer&& other) noexcept {
    if (this != &other) {
        reset();
        device_ = std::exchange(other.device_, VK_NULL_HANDLE);
        buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
        memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
        size_ = std::exchange(other.size_, 0);
        mapped_ = std::exchange(other.mapped_, nullptr);
        coherent_ = other.coherent_;
    }
    return *this;
}

void VulkanBuffer::flush() const {
    if (coherent_ || mapped_ == nullptr) return;
    VkMappedMemoryRange range{};
    range.sType = VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE;
    range.memory = memory_;
    range.size = VK_WHOLE_SIZE;
    vk_check(vkFlushMappedMemoryRanges(device_, 1, &range), "vkFlushMappedMemoryRanges");
}

void VulkanBuffer::invalidate() const {
    if (coherent_ || mapped_ == nullptr) return;
    VkMappedMemoryRange range{};
    range.sType = VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE;
    range.memory = memory_;
    range.size = VK_WHOLE_SIZE;
    vk_check(vkInvalidateMappedMemoryRanges(device_, 1, &range), "vkInvalidateMappedMemoryRanges");
}

void VulkanBuffer::reset() {
    if (device_ == VK_NULL_HANDLE) return;
    if (buffer_ != VK_NULL_HANDLE) vkDestroyBuffer(device_, buffer_, nullptr);
    if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr);  // unmaps
    buffer_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
    mapped_ = nullptr;
    size_ = 0;
}

// --- VulkanImage ----------------------------------------------------------------------------

VulkanImage::VulkanImage(const VulkanContext& context, uint32_t width, uint32_t height, uint32_t layers,
                         VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect, bool array)
    : device_(context.device()), width_(width), height_(height), layers_(layers), aspect_(aspect) {
    try {
        VkImageCreateInfo info{};
        info.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
        info.imageType = VK_IMAGE_TYPE_2D;
        info.format = format;
        info.extent = {width, height, 1};
        info.mipLevels = 1;
        info.arrayLayers = layers;
        info.samples = VK_SAMPLE_COUNT_1_BIT;
        info.tiling = VK_IMAGE_TILING_OPTIMAL;
        info.usage = usage;
        info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
        info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
        vk_check(vkCreateImage(device_, &info, nullptr, &image_), "vkCreateImage");
        VkMemoryRequirements req{};
        vkGetImageMemoryRequirements(device_, image_, &req);
        VkMemoryAllocateInfo alloc{};
        alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
        alloc.allocationSize = req.size;
        alloc.memoryTypeIndex = context.memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
        vk_check(vkAllocateMemory(device_, &alloc, nullptr, &memory_), "vkAllocateMemory (image)");
        vk_check(vkBindImageMemory(device_, image_, memory_, 0), "vkBindImageMemory");
        VkImageViewCreateInfo view{};
        view.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
        view.image = image_;
        array = array || layers > 1;
        view.viewType = array ? VK_IMAGE_VIEW_TYPE_2D_ARRAY : VK_IMAGE_VIEW_TYPE_2D;
        view.format = format;
        view.subresourceRange = {aspect, 0, 1, 0, layers};
        vk_check(vkCreateImageView(device_, &view, nullptr, &view_), "vkCreateImageView");
        for (uint32_t layer = 0; array && layer < layers; ++layer) {
            view.viewType = VK_IMAGE_VIEW_TYPE_2D;
            view.subresourceRange = {aspect, 0, 1, layer, 1};
            VkImageView layer_view = VK_NULL_HANDLE;
            vk_check(vkCreateImageView(device_, &view, nullptr, &layer_view), "vkCreateImageView (layer)");
            layer_views_.push_back(layer_view);
        }
    } catch (...) {
        reset();
        throw;
    }
}

VulkanImage& VulkanImage::operator=(VulkanImage&& other) noexcept {
    if (this != &other) {
        reset();
        device_ = std::exchange(other.device_, VK_NULL_HANDLE);
        image_ = std::exchange(other.image_, VK_NULL_HANDLE);
        memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
        view_ = std::exchange(other.view_, VK_NULL_HANDLE);
        layer_views_ = std::exchange(other.layer_views_, {});
        width_ = other.width_;
        height_ = other.height_;
        layers_ = other.layers_;
        aspect_ = other.aspect_;
    }
    return *this;
}

void VulkanImage::reset() {
    if (device_ == VK_NULL_HANDLE) return;
    for (VkImageView v : layer_views_) vkDestroyImageView(device_, v, nullptr);
    layer_views_.clear();
    if (view_ != VK_NULL_HANDLE) vkDestroyImageView(device_, view_, nullptr);
    if (image_ != VK_NULL_HANDLE) vkDestroyImage(device_, image_, nullptr);
    if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr);
    view_ = VK_NULL_HANDLE;
    image_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
    width_ = height_ = 0;
}

void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, uint32_t layers,
                   VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage,
                   VkAccessFlags2 dst_access, VkImageLayout old_layout, VkImageLayout new_layout) {
    VkImageMemoryBarrier2 b{};
    b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2;
    b.srcStageMask = src_stage;
    b.srcAccessMask = src_access;
    b.dstStageMask = dst_stage;
    b.dstAccessMask = dst_access;
    b.oldLayout = old_layout;
    b.newLayout = new_layout;
    b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = image;
    b.subresourceRange = {aspect, 0, 1, 0, layers};
    VkDependencyInfo dep{};
    dep.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO;
    dep.imageMemoryBarrierCount = 1;
    dep.pImageMemoryBarriers = &b;
    vkCmdPipelineBarrier2(cmd, &dep);
}

}  // namespace hab

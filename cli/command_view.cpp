// `hab view DUMP.exr`: the progressive display of a per-level dump in a window (keys: see
// cli/view_loop.hpp).
#include <GLFW/glfw3.h>

#include <algorithm>
#include <optional>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/display_views.hpp"
#include "cli/display_window.hpp"
#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"
#include "cli/png_io.hpp"
#include "cli/view_loop.hpp"

namespace hab::cli {
namespace {

std::string attribute_or(const PyramidSnapshot& snapshot, const std::string& key, const std::string& fallback) {
    for (const auto& [k, v] : snapshot.attributes) {
        if (k == key) return v;
    }
    return fallback;
}

// With the validation layer on (HAB_VULKAN_VALIDATION=1), any message it recorded fails the run.
}  // namespace

int validation_outcome(const DisplayWindow& window) {
    const std::vector<std::string> messages = window.context().validation_messages();
    for (const std::string& m : messages) fmt::print(stderr, "hab view: Vulkan validation: {}\n", m);
    return messages.empty() ? kExitSuccess : kExitFailure;
}

CLI::App* add_view_command(CLI::App& app, ViewOptions& o) {
    CLI::App* command = app.add_subcommand("view", "Show a per-level dump in a window (the progressive display)");
    command->add_option("file", o.file, "Level dump (multipart EXR written by --dump)")->required();
    command->add_option("--master", o.master, "Master EXR: enables the error view (key 5)");
    command->add_option("--view", o.view, "First view: scanout | level | flags | samples | error")->capture_default_str();
    command->add_option("--level", o.level, "Level of the level view")->capture_default_str();
    command->add_option("--scale", o.scale, "Screen pixels per image pixel [default: the largest whole scale up to 1024x768]");
    command->add_option("--exposure", o.exposure, "Exposure of the image views")->capture_default_str();
    command->add_option("--frames", o.frames, "Close after this many frames (0: when the window is closed)")
        ->check(no_minus_sign())
        ->capture_default_str();
    command->add_option("--device", o.device, "Vulkan device index (`hab render --device list` lists them)");
    return command;
}

int run_view(const ViewOptions& options) {
    ViewMode mode = view_option(options.view, options.master);
    if (options.scale < 0) throw UsageError(fmt::format("--scale: must be at least 1, got {}", options.scale));
    if (!(options.exposure > 0)) throw UsageError(fmt::format("--exposure: must be positive, got {}", options.exposure));
    int device = -1;
    if (!options.device.empty()) {
        try {
            device = std::stoi(options.device);
        } catch (const std::exception&) {
            throw UsageError("--device: expected a device index, got '" + options.device + "'");
        }
    }
    const PyramidSnapshot snapshot = read_level_dump(options.file);
    const auto [width, height] = dump_image_size(snapshot);
    std::optional<Image> master;
    if (!options.master.empty()) master = read_exr(options.master);
    const int levels = static_cast<int>(snapshot.levels.size());
    if (options.level < 0 || options.level >= levels) {
        throw UsageError(fmt::format("--level: {} is not a level of '{}' (levels 0 to {})", options.level, options.file, levels - 1));
    }
    const int scale = options.scale > 0 ? options.scale : default_view_scale(width, height);

    VulkanContextOptions context_options;
    context_options.device = device;
    DisplayWindow window("hab view", width * scale, height * scale, context_options);
    const std::string pass = snapshot.pass < 0 ? std::string("end") : std::to_string(snapshot.pass);
    return show_views(window, snapshot, width, height, master, mode, options.level, options.exposure, options.frames,
                      fmt::format("hab view: {} | pass {} | spp {}", options.file, pass,
                                  attribute_or(snapshot, "spp_shaded", "?")));
}

int default_view_scale(int width, int height) { return std::max(1, std::min(1024 / width, 768 / height)); }

int show_views(DisplayWindow& window, const PyramidSnapshot& snapshot, int width, int height,
               const std::optional<Image>& master, ViewMode mode, int level, double exposure, uint64_t frames,
               const std::string& title) {
    const int levels = static_cast<int>(snapshot.levels.size());
    bool changed = true;
    Image shown;
    while (!window.should_close()) {
        for (int key : window.poll_keys()) {
            const ViewMode before = mode;
            const int before_level = level;
            if (key == GLFW_KEY_1) mode = ViewMode::scanout;
            if (key == GLFW_KEY_2) mode = ViewMode::level;
            if (key == GLFW_KEY_3) mode = ViewMode::flags;
            if (key == GLFW_KEY_4) mode = ViewMode::samples;
            if (key == GLFW_KEY_5 && master) mode = ViewMode::error;
            if (key == GLFW_KEY_6 && snapshot.levels.back().has_z()) mode = ViewMode::geometry;
            if (key == GLFW_KEY_UP || key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD) level = std::min(level + 1, levels - 1);
            if (key == GLFW_KEY_DOWN || key == GLFW_KEY_MINUS || key == GLFW_KEY_KP_SUBTRACT) level = std::max(level - 1, 0);
            if (key == GLFW_KEY_E) exposure *= 2;
            if (key == GLFW_KEY_D) exposure /= 2;
            if (key == GLFW_KEY_Q || key == GLFW_KEY_ESCAPE) return validation_outcome(window);
            changed |= mode != before || level != before_level || key == GLFW_KEY_E || key == GLFW_KEY_D;
        }
        if (changed) {
            const Image view = view_image(snapshot, width, height, mode, level, master);
            shown = mode == ViewMode::scanout || mode == ViewMode::level ? tonemapped(view, exposure) : view;
            const int shown_level = mode == ViewMode::level ? level : finest_complete_level(snapshot);
            window.set_title(fmt::format("{} | {} | level {}", title, to_string(mode), shown_level));
        }
        window.present(shown);
        if (changed) {
            // For scripts and tests: the first frame of each view.
            fmt::print("frame {}: {} view, level {}\n", window.frames_presented(), to_string(mode), level);
            std::fflush(stdout);
            changed = false;
        }
        if (frames > 0 && window.frames_presented() >= frames) break;
        glfwWaitEventsTimeout(0.02);
    }
    return validation_outcome(window);
}

}  // namespace hab::cli

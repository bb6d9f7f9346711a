// `hab view DUMP.exr`: the progressive display of a per-level dump in a window (keys: see
// cli/view_loop.hpp).
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cstdlib>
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
    command->add_option("--view", o.view, "First view: scanout | level | flags | samples | error | geometry")->capture_default_str();
    command->add_option("--level", o.level, "Level of the level view")->capture_default_str();
    command->add_option("--scale", o.scale, "Screen pixels per image pixel [default: the largest whole scale up to 1024x768]");
    command->add_option("--exposure", o.exposure, "Exposure of the image views")->capture_default_str();
    command->add_option("--frames", o.frames, "Close after this many frames (0: when the window is closed)")
        ->check(no_minus_sign())
        ->capture_default_str();
    command->add_option("--device", o.device, "Vulkan device index (`hab render --device list` lists them)");
    command->add_flag("--hide-overlay", o.hide_overlay,
                      "Start with the overlay (view, level, colours, keys) hidden; H shows it");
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
    ViewLoopOptions loop;
    loop.mode = mode;
    loop.level = options.level;
    loop.exposure = options.exposure;
    loop.frames = options.frames;
    std::string spp = attribute_or(snapshot, "spp_shaded", "?");
    char* end = nullptr;
    const double spp_value = std::strtod(spp.c_str(), &end);
    if (!spp.empty() && end == spp.c_str() + spp.size()) spp = fmt::format("{:.3f}", spp_value);
    loop.title = fmt::format("hab view: {} | pass {} | spp {}", options.file, pass, spp);
    loop.overlay = !options.hide_overlay;
    return show_views(window, snapshot, width, height, master, loop);
}

int default_view_scale(int width, int height) { return std::max(1, std::min(1024 / width, 768 / height)); }

std::vector<OverlayLine> view_overlay_lines(const PyramidSnapshot& snapshot, int width, int height, bool has_master,
                                            ViewMode mode, int level, double exposure, const std::string& title) {
    const int levels = static_cast<int>(snapshot.levels.size());
    const int shown_level = mode == ViewMode::level ? level : finest_complete_level(snapshot);
    std::vector<OverlayLine> lines;
    lines.push_back({{title}});
    const char* what = "";
    switch (mode) {
        case ViewMode::scanout: what = "scan-out: the finest complete level, interpolated to every pixel"; break;
        case ViewMode::level: what = "one level, interpolated to every pixel"; break;
        case ViewMode::flags: what = "localization map"; break;
        case ViewMode::samples: what = "shaded samples"; break;
        case ViewMode::error: what = "error against the master"; break;
        case ViewMode::geometry: what = "Z pyramid (geometry criterion)"; break;
    }
    lines.push_back({{fmt::format("view {}: {} | level {} of 0-{}", to_string(mode), what, shown_level, levels - 1)}});
    if (mode == ViewMode::scanout || mode == ViewMode::level) {
        lines.push_back({{fmt::format("exposure {:g} (sRGB, clamped to 1)", exposure)}});
    }
    const ViewLegend legend = view_legend(snapshot, width, height, mode);
    if (!legend.heading.empty()) lines.push_back({{legend.heading}});
    // Three entries to a line: a line stays short enough for a small window.
    for (size_t i = 0; i < legend.entries.size(); i += 3) {
        OverlayLine line;
        for (size_t k = i; k < std::min(i + 3, legend.entries.size()); ++k) {
            line.push_back({"  "});
            line.push_back(overlay_swatch(legend.entries[k].colour));
            line.push_back({" " + legend.entries[k].label});
        }
        lines.push_back(std::move(line));
    }
    std::string views = "keys: 1 scan-out  2 level  3 map  4 samples";
    if (has_master) views += "  5 error";
    if (snapshot.levels.back().has_z()) views += "  6 Z";
    lines.push_back({{views}});
    lines.push_back({{"      Up/Down level  E/D exposure  H this help  Q quit"}});
    return lines;
}

int show_views(DisplayWindow& window, const PyramidSnapshot& snapshot, int width, int height,
               const std::optional<Image>& master, const ViewLoopOptions& options) {
    const int levels = static_cast<int>(snapshot.levels.size());
    ViewMode mode = options.mode;
    int level = options.level;
    double exposure = options.exposure;
    bool overlay = options.overlay;
    bool changed = true;
    Image shown;
    std::vector<OverlayLine> lines;
    std::pair<int, int> capacity{-1, -1};
    OverlayGrid grid;
    while (!window.should_close()) {
        bool overlay_toggled = false;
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
            if (key == GLFW_KEY_H) {
                overlay = !overlay;
                overlay_toggled = true;
            }
            if (key == GLFW_KEY_Q || key == GLFW_KEY_ESCAPE) return validation_outcome(window);
            changed |= mode != before || level != before_level || key == GLFW_KEY_E || key == GLFW_KEY_D;
        }
        if (changed) {
            const Image view = view_image(snapshot, width, height, mode, level, master);
            shown = mode == ViewMode::scanout || mode == ViewMode::level ? tonemapped(view, exposure) : view;
            const int shown_level = mode == ViewMode::level ? level : finest_complete_level(snapshot);
            window.set_title(fmt::format("{} | {} | level {}", options.title, to_string(mode), shown_level));
            lines = view_overlay_lines(snapshot, width, height, master.has_value(), mode, level, exposure, options.title);
            capacity = {-1, -1};
        }
        if (window.overlay_capacity() != capacity) {  // a new view, or the window was resized
            capacity = window.overlay_capacity();
            grid = layout_overlay(lines, capacity.first, capacity.second);
        }
        window.present(shown, overlay ? grid : OverlayGrid{});
        if (changed || overlay_toggled) {
            // For scripts and tests: the first frame of each view, and what the overlay says.
            if (changed) fmt::print("frame {}: {} view, level {}\n", window.frames_presented(), to_string(mode), level);
            if (overlay_toggled) fmt::print("frame {}: overlay {}\n", window.frames_presented(), overlay ? "shown" : "hidden");
            if (overlay) {
                for (const OverlayLine& line : lines) fmt::print("  overlay: {}\n", plain_text(line));
            }
            std::fflush(stdout);
            changed = false;
        }
        if (options.frames > 0 && window.frames_presented() >= options.frames) break;
        glfwWaitEventsTimeout(0.02);
    }
    return validation_outcome(window);
}

}  // namespace hab::cli

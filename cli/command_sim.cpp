// `hab sim`: the cycle-level model of the hierarchical accumulation buffer's controller
// (hw_model/controller, docs/controller.md): renderer -> controller -> image and statistics.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <unistd.h>

#include <GLFW/glfw3.h>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/report.hpp"
#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"
#include "cli/png_io.hpp"
#include "cli/progress.hpp"
#include "cli/view_loop.hpp"
#include "hw_model/controller/config.hpp"
#include "hw_model/controller/controller.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/trace.hpp"
#include "hw_model/golden_model.hpp"

namespace hab::cli {
namespace {

struct SimPlan {
    const AnalyticSceneEntry* scene = nullptr;
    SamplerKind sampler = SamplerKind::sobol;
    int width = 0;
    int height = 0;
    HierarchicalParams params;
    std::optional<Lattice> lattice;
    std::optional<Image> master;
    ctl::ControllerConfig hardware;
    ctl::SchedulePolicy schedule = ctl::SchedulePolicy::sample_major;
    ctl::TraceWindow trace_window;
    enum class DumpAt { end, pass, level } dump_at = DumpAt::end;
    int64_t dump_index = 0;
};

// The traffic and energy summary (hw_model/controller/memory_energy.hpp), from the stats.
std::vector<std::string> memory_energy_lines(const nlohmann::json& stats, const ctl::MemoryConfig& memory) {
    const auto number = [&](const std::string& key) { return stats.at(key).get<double>(); };
    const auto micro = [&](const std::string& key) { return fmt::format("{:.1f}", number(key) * 1e-6); };
    std::vector<std::string> lines;
    if (memory.kind == "dram") {
        lines.push_back(fmt::format("DRAM traffic: {:.3f} MB read, {:.3f} MB written ({:.0f} + {:.0f} bursts of {} B)",
                                    number("dram.bytes_read") * 1e-6, number("dram.bytes_written") * 1e-6,
                                    number("memory.dram.read_bursts"), number("memory.dram.write_bursts"),
                                    memory.dram.burst_bytes));
        std::string by_client;
        for (const auto& [key, value] : stats.items()) {
            static const std::string prefix = "energy_pj.by_client.";
            if (key.rfind(prefix, 0) != 0) continue;
            by_client += fmt::format("{}{} {:.1f}", by_client.empty() ? "" : ", ", key.substr(prefix.size()),
                                     value.get<double>() * 1e-6);
        }
        lines.push_back(fmt::format("energy: {} uJ a frame: DRAM {} (activate {}, read {}, write {}, refresh {}, background {}){}; "
                                    "by client: {}",
                                    micro("energy_pj.total"), micro("energy_pj.dram.total"), micro("energy_pj.dram.activate"),
                                    micro("energy_pj.dram.read"), micro("energy_pj.dram.write"),
                                    micro("energy_pj.dram.refresh"), micro("energy_pj.dram.background"),
                                    (memory.sram.bytes > 0 ? ", level store " + micro("energy_pj.sram.total") : "") +
                                        (memory.cache.bytes > 0 ? ", record cache " + micro("energy_pj.cache.total") : ""),
                                    by_client));
    } else if (memory.sram.bytes > 0 || memory.cache.bytes > 0) {
        lines.push_back(fmt::format("energy: {}{} uJ (the flat memory has no energy model; memory.kind \"dram\" does)",
                                    memory.sram.bytes > 0 ? "level store " + micro("energy_pj.sram.total") : "",
                                    memory.cache.bytes > 0 ? std::string(memory.sram.bytes > 0 ? ", " : "") +
                                                                 "record cache " + micro("energy_pj.cache.total")
                                                           : ""));
    }
    return lines;
}

// --dump-after: "pass:K" (after the K-th pass boundary, counting from 0, in completion order)
// or "level:L" (once level L is complete).
void parse_dump_after(const std::string& text, SimPlan& plan) {
    if (text.empty()) return;
    const size_t colon = text.find(':');
    const std::string kind = text.substr(0, colon);
    const std::string number = colon == std::string::npos ? "" : text.substr(colon + 1);
    if ((kind != "pass" && kind != "level") || number.empty() || number.find_first_not_of("0123456789") != std::string::npos ||
        number.size() > 9) {
        throw UsageError("--dump-after: expected pass:K or level:L (K, L whole numbers), got '" + text + "'");
    }
    plan.dump_at = kind == "pass" ? SimPlan::DumpAt::pass : SimPlan::DumpAt::level;
    plan.dump_index = std::stoll(number);
    if (plan.dump_at == SimPlan::DumpAt::level && plan.dump_index > plan.params.levels) {
        throw UsageError(fmt::format("--dump-after: level {} beyond the finest level {}", plan.dump_index, plan.params.levels));
    }
}

SimPlan plan_sim(const SimOptions& o) {
    SimPlan plan;
    check_spp(o.spp);
    try {
        plan.schedule = ctl::parse_schedule_policy(o.schedule);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--schedule: ") + error.what());
    }
    plan.scene = &scene_option(o.scene);
    plan.sampler = sampler_option(o.sampler);
    const SceneInfo& info = plan.scene->info;
    plan.width = extent_option("--width", o.width_option, o.width, info.default_width);
    plan.height = extent_option("--height", o.height_option, o.height, info.default_height);

    plan.params = hierarchical_params_option(o.hierarchical, o.spp, info);
    const HierarchicalParams& p = plan.params;
    require_scene_supports(p, info);
    try {
        validate(p);
        plan.lattice.emplace(plan.width, plan.height, p.levels);
        if (samples_per_level(*plan.lattice, p)[0] == 0) {
            throw std::invalid_argument(fmt::format("--spp {} gives N_0 = 0 samples on level 0: raise the spp, lower alpha or use fewer levels",
                                                    format_number(p.spp)));
        }
    } catch (const std::invalid_argument& error) {
        throw UsageError(error.what());
    }
    {
        // The controller model's memory (its pyramid store and the reconstruction it returns),
        // checked against this machine's before anything is allocated, as render's is.
        const Lattice& lat = *plan.lattice;
        uint64_t level_points = 0;
        for (int l = 0; l <= lat.levels(); ++l) level_points += static_cast<uint64_t>(lat.points(l));
        const uint64_t store = static_cast<uint64_t>(lat.padded_pixels()) * (2 * sizeof(ctl::PointRecord) + 2 * sizeof(Rgb) + 7) +
                               level_points * sizeof(ctl::PointRecord);
        const uint64_t needed = store + reconstruction_memory_bytes(lat, sizeof(float));
        const uint64_t limit = physical_memory_bytes();
        if (limit != 0 && needed > limit) {
            const double gib = 1024.0 * 1024.0 * 1024.0;
            throw std::runtime_error(fmt::format("image {}x{} padded to {}x{} (m = {}) needs {:.3f} GiB for the controller "
                                                 "model, more than the {:.3f} GiB of this machine",
                                                 plan.width, plan.height, lat.padded_width(), lat.padded_height(),
                                                 lat.levels(), static_cast<double>(needed) / gib,
                                                 static_cast<double>(limit) / gib));
        }
    }
    if (!o.hw.empty()) plan.hardware = hardware_option(o.hw);
    try {
        plan.trace_window = ctl::parse_trace_window(o.trace_window);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--trace-window: ") + error.what());
    }
    parse_dump_after(o.dump_after, plan);
    if (!o.dump_after.empty() && o.dump.empty()) throw UsageError("--dump-after needs --dump FILE.exr");
    check_out_option(o.out);
    for (const auto& [option, path] : {std::pair{"--stats", &o.stats}, std::pair{"--dump", &o.dump}, std::pair{"--trace", &o.trace},
                                       std::pair{"--chrome-trace", &o.chrome_trace}, std::pair{"--png", &o.png},
                                       std::pair{"--flags-png", &o.flags_png}, std::pair{"--report", &o.report}}) {
        if (path->empty()) continue;
        try {
            check_output_path(*path);
        } catch (const std::runtime_error& error) {
            throw std::runtime_error(std::string(option) + ": " + error.what());
        }
    }
    plan.master = master_option(o.master, plan.width, plan.height);
    return plan;
}

// The Vulkan renderer's options (the shadow maps at --shadow-resolution or its default).
SceneRendererOptions scene_renderer_options(const SimOptions& options, const SimPlan& plan) {
    const int full = resolved_shadow_resolution(plan.scene->info, options.shadow_resolution, plan.width, plan.height);
    return {options.device, 0, full,
            resolved_coarse_shadow_resolution(plan.scene->info, options.coarse_shadow_resolution, full)};
}

}  // namespace

CLI::App* add_sim_command(CLI::App& app, SimOptions& o) {
    CLI::App* command = app.add_subcommand("sim", "Run the cycle-level model of the hierarchical accumulation buffer controller");
    command->add_option("--scene", o.scene, "Scene (see `hab scenes`)")->capture_default_str();
    command->add_option("--hw", o.hw, "Hardware configuration JSON [default: the built-in defaults, docs/controller.md]");
    command->add_option("--stats", o.stats, "Write statistics, the resolved configuration and its hash as JSON");
    command->add_option("--schedule", o.schedule, "sample-major | level-major")->capture_default_str();
    command->add_option("--spp", o.spp, "Average samples per pixel N")->capture_default_str();
    add_hierarchical_options(command, o.hierarchical);
    command->add_option("--sampler", o.sampler, "random | halton | sobol")->capture_default_str();
    command->add_option("--seed", o.seed, "Sampler seed")->check(no_minus_sign())->capture_default_str();
    o.width_option = command->add_option("--width", o.width, "Image width [default: the scene's]");
    o.height_option = command->add_option("--height", o.height, "Image height [default: the scene's]");
    command->add_option("--device", o.device, "Vulkan scenes: device index N, or 'list'");
    add_shadow_resolution_option(command, o.shadow_resolution, o.coarse_shadow_resolution);
    command->add_option("--out", o.out, "Output EXR (float32 RGB): the final image")->capture_default_str();
    command->add_option("--png", o.png, "Also write a tone-mapped sRGB PNG of the final image");
    command->add_option("--flags-png", o.flags_png, "Write the localization map as a PNG (the paper's figure 5 colours)");
    command->add_option("--dump", o.dump, "Write the pyramid as a per-level dump (multipart EXR, docs/formats.md)");
    command->add_option("--dump-after", o.dump_after, "When to dump: pass:K (K-th pass boundary, from 0) or level:L [default: the end]");
    command->add_option("--trace", o.trace, "Write a VCD trace (GTKWave) of unit states and link occupancy");
    command->add_option("--chrome-trace", o.chrome_trace, "Write a Chrome trace JSON (Perfetto) of unit states and link occupancy");
    command->add_option("--trace-window", o.trace_window, "Cycles A:B the traces cover")->capture_default_str();
    command->add_flag("--view", o.view, "Show the progressive scan-out in a window while the model runs (needs a display)");
    command->add_flag("--view-close", o.view_close, "With --view: close the window when the frame is done");
    command->add_option("--view-scale", o.view_scale, "With --view: screen pixels per image pixel [default: the largest that fits]");
    command->add_flag("--hide-overlay", o.view_hide_overlay, "With --view: start with the overlay hidden; H shows it");
    command->add_option("--master", o.master, "Master EXR of the same size: print every error measure against it");
    command->add_option("--report", o.report,
                        "Write every figure printed, typed, with the resolved parameters and statistics, as JSON");
    return command;
}

int run_sim(const SimOptions& options) {
    if (list_devices_if_asked(options.device)) return kExitSuccess;
    const SimPlan plan = plan_sim(options);
    const SceneInfo& info = plan.scene->info;
    const auto sampler = scene_sampler(plan.sampler, options.seed, info);
    if (options.view_scale < 0) throw UsageError(fmt::format("--view-scale: must be at least 1, got {}", options.view_scale));
    // The window opens first: without a display the run stops here, before any work.
    std::unique_ptr<DisplayWindow> window;
    bool overlay = !options.view_hide_overlay;
    if (options.view) {
        VulkanContextOptions window_options;
        if (!options.device.empty()) window_options.device = std::stoi(options.device);
        const int scale = options.view_scale > 0 ? options.view_scale : default_view_scale(plan.width, plan.height);
        window = std::make_unique<DisplayWindow>("hab sim", plan.width * scale, plan.height * scale, window_options);
    }
    const SceneRendererOptions renderer_options = scene_renderer_options(options, plan);
    const int shadow_resolution = renderer_options.shadow_resolution;
    const std::unique_ptr<Renderer> scene_renderer = make_scene_renderer(info, sampler, renderer_options);
    ProgressRenderer counted(*scene_renderer, 0, "hab sim", nullptr);  // counts the samples shaded so far
    Renderer* renderer = &counted;

    nlohmann::json configuration = {
        {"hardware", ctl::to_json(plan.hardware)},
        {"algorithm", ctl::to_json(plan.params)},
        {"run",
         {{"scene", info.name},
          {"width", plan.width},
          {"height", plan.height},
          {"schedule", ctl::to_string(plan.schedule)},
          {"sampler", std::string(to_string(plan.sampler))},
          {"seed", options.seed}}},
    };
    if (shadow_resolution != 0) configuration["run"]["shadow_resolution"] = shadow_resolution;  // Vulkan scenes
    if (renderer_options.coarse_shadow_resolution != 0) {
        configuration["run"]["coarse_shadow_resolution"] = renderer_options.coarse_shadow_resolution;
    }
    const std::string hash = ctl::config_hash(configuration);

    ctl::Controller controller(*renderer, *plan.lattice, plan.params, plan.hardware, plan.schedule);
    std::optional<ctl::Tracer> tracer;
    if (!options.trace.empty() || !options.chrome_trace.empty()) {
        tracer.emplace(controller.simulator(), plan.trace_window, options.trace, options.chrome_trace, plan.hardware.clock_mhz);
        controller.simulator().on_cycle_end = [&](uint64_t cycle) { tracer->sample(cycle); };
    }
    std::optional<PyramidSnapshot> dump;
    int64_t passes_done = 0;
    controller.on_pass_done = [&](const ctl::PassRequest&, uint64_t, const ctl::PyramidStore& store) {
        if (plan.dump_at == SimPlan::DumpAt::pass && passes_done == plan.dump_index) dump = store.snapshot(passes_done);
        ++passes_done;
        if (window) window->poll_keys();  // stays responsive (and movable) between frames
    };
    if (window) {
        const double pixels = static_cast<double>(plan.width) * plan.height;
        controller.on_frame = [&, pixels](const Image& frame, int level, uint64_t cycle) {
            if (window->should_close()) return;  // closed mid-run: the run goes on without it
            for (int key : window->poll_keys()) {
                if (key == GLFW_KEY_H) overlay = !overlay;
            }
            const double spp = static_cast<double>(counted.shaded_samples()) / pixels;
            window->set_title(fmt::format("hab sim: {} | level {} | pass {} | spp {:.3f} | cycle {}", info.name, level,
                                          passes_done, spp, cycle));
            const std::vector<OverlayLine> lines{
                {{fmt::format("hab sim: {} {}x{}, running", info.name, plan.width, plan.height)}},
                {{fmt::format("scan-out of level {} of 0-{} | pass {} | {:.3f} spp shaded", level, plan.lattice->levels(),
                              passes_done, spp)}},
                {{fmt::format("cycle {} ({:.3f} ms at {} MHz)", cycle, static_cast<double>(cycle) / (plan.hardware.clock_mhz * 1e3),
                              plan.hardware.clock_mhz)}},
                {{"keys: H this help (the views come when the frame is done)"}},
            };
            const auto [columns, rows] = window->overlay_capacity();
            window->present(tonemapped(frame), overlay ? layout_overlay(lines, columns, rows) : OverlayGrid{});
            fmt::print("frame {}: scanout of level {} at cycle {}\n", window->frames_presented(), level, cycle);
            std::fflush(stdout);
        };
    }
    controller.on_level_done = [&](int level, uint64_t, const ctl::PyramidStore& store) {
        if (plan.dump_at == SimPlan::DumpAt::level && level == plan.dump_index) dump = store.snapshot(passes_done - 1);
    };
    const ctl::ControllerResult result = controller.run();
    if (!options.dump.empty() && plan.dump_at == SimPlan::DumpAt::end) dump = controller.store().snapshot(-1);
    if (!options.dump.empty() && !dump) {  // nothing written yet: the traces' temporary files go too
        throw UsageError(fmt::format("--dump-after pass:{}: the frame took only {} passes", plan.dump_index, passes_done));
    }
    if (tracer) tracer->finish();
    const Reconstruction& r = result.reconstruction;
    const double cycles_per_second = static_cast<double>(result.cycles) / std::max(result.wall_seconds, 1e-9);
    const double model_seconds = std::max(result.wall_seconds - result.renderer_seconds, 0.0);
    const double clock_hz = plan.hardware.clock_mhz * 1e6;

    fmt::print("scene: {}\n", info.name);
    fmt::print("size: {}x{} (padded {}x{}, levels {})\n", plan.width, plan.height, plan.lattice->padded_width(),
               plan.lattice->padded_height(), plan.lattice->levels());
    fmt::print("schedule: {}, word format: {}, configuration hash: {}\n", ctl::to_string(plan.schedule),
               plan.hardware.word_format.name(), hash);
    std::string n_per_level;
    for (uint32_t n : r.n_per_level) n_per_level += fmt::format(" {}", n);
    fmt::print("N_l (levels 0..{}):{}\n", plan.lattice->levels(), n_per_level);
    fmt::print("spp shaded: {} ({} samples, {} failsafe extra)\n", format_number(r.spp()), r.shaded_samples,
               r.failsafe_extra_samples);
    if (r.primary_samples > 0) {
        fmt::print("primary spp: {} ({} primary samples; the G-buffer{}: {} cycles of work)\n",
                   format_number(r.primary_spp()), r.primary_samples,
                   plan.params.geometry_criterion ? " and the Z pyramid" : "",
                   result.stats.at("geometry.accumulate_cycles").get<uint64_t>() +
                       result.stats.at("geometry.build_cycles").get<uint64_t>());
    }
    const auto counts = r.flag_counts();
    std::string shares;
    for (int f = 0; f < kPointFlagCount; ++f) {
        shares += fmt::format("{}{} {}", f == 0 ? "" : ", ", to_string(static_cast<PointFlag>(f)), counts[static_cast<size_t>(f)]);
    }
    fmt::print("points: {}\n", shares);
    for (int l = 0; l <= plan.lattice->levels(); ++l) {
        fmt::print("level {} complete at cycle {}\n", l, result.stats.at(fmt::format("level.{}.complete_cycle", l)).get<uint64_t>());
    }
    fmt::print("cycles: {} to the final level ({:.6g} ms at {} MHz), {} with the final scan-out frame\n",
               result.reconstruction_cycles, 1e3 * static_cast<double>(result.reconstruction_cycles) / clock_hz,
               plan.hardware.clock_mhz, result.cycles);
    fmt::print("memory: {} reads, {} writes, {} bytes\n", result.stats.at("memory.reads").get<uint64_t>(),
               result.stats.at("memory.writes").get<uint64_t>(),
               result.stats.at("memory.read_bytes").get<uint64_t>() + result.stats.at("memory.write_bytes").get<uint64_t>());
    if (plan.hardware.memory.kind == "dram") {
        const auto stat = [&](const char* key) { return static_cast<double>(result.stats.at(key).get<uint64_t>()); };
        const double accesses = std::max(1.0, stat("memory.dram.row_hits") + stat("memory.dram.row_misses") +
                                                  stat("memory.dram.row_conflicts"));
        const ctl::DramConfig& dram = plan.hardware.memory.dram;
        fmt::print("DRAM {} ({} channels x {} B bursts): row hits {:.1f}%, misses {:.1f}%, conflicts {:.1f}%; data buses "
                   "{:.1f}% busy; {} requests waited for a refresh\n",
                   dram.preset, dram.channels, dram.burst_bytes, 100.0 * stat("memory.dram.row_hits") / accesses,
                   100.0 * stat("memory.dram.row_misses") / accesses, 100.0 * stat("memory.dram.row_conflicts") / accesses,
                   100.0 * stat("memory.bus_busy_cycles") / (static_cast<double>(dram.channels) * static_cast<double>(std::max<uint64_t>(result.cycles, 1))),
                   result.stats.at("memory.dram.refresh_waits").get<uint64_t>());
    }
    if (plan.hardware.memory.sram.bytes > 0) {
        const auto stat = [&](const char* key) { return result.stats.at(key).get<uint64_t>(); };
        const uint64_t on_chip = stat("sram.reads") + stat("sram.writes");
        if (stat("sram.levels_on_chip") == 0) {
            fmt::print("level store: {} bytes hold no level (level 0's records need {}); every access goes to the {} memory\n",
                       plan.hardware.memory.sram.bytes, stat("sram.level0_bytes"), plan.hardware.memory.kind);
        } else {
            fmt::print("level store: {} of {} bytes hold levels 0-{}; {} of {} accesses ({:.1f}%) on chip\n",
                       stat("sram.footprint_bytes"), plan.hardware.memory.sram.bytes,
                       static_cast<int64_t>(stat("sram.levels_on_chip")) - 1, on_chip,
                       on_chip + stat("memory.reads") + stat("memory.writes"),
                       100.0 * static_cast<double>(on_chip) /
                           static_cast<double>(std::max<uint64_t>(1, on_chip + stat("memory.reads") + stat("memory.writes"))));
        }
    }
    if (plan.hardware.memory.cache.bytes > 0) {
        const auto stat = [&](const char* key) { return result.stats.at(key).get<uint64_t>(); };
        const uint64_t reads = stat("cache.read_hits") + stat("cache.read_misses");
        fmt::print("record cache: {} bytes; line reads {:.1f}% hits ({} of {}), {} write hits, {} writes around it; "
                   "{} fills, {} write-backs ({} at the end of the frame, {} cycles)\n",
                   plan.hardware.memory.cache.bytes,
                   100.0 * static_cast<double>(stat("cache.read_hits")) / static_cast<double>(std::max<uint64_t>(reads, 1)),
                   stat("cache.read_hits"), reads, stat("cache.write_hits"), stat("cache.write_arounds"), stat("cache.fills"),
                   stat("cache.writebacks") + stat("cache.flush_writebacks"), stat("cache.flush_writebacks"),
                   result.cycles - stat("cycles.before_flush"));
    }
    for (const std::string& line : memory_energy_lines(result.stats, plan.hardware.memory)) fmt::print("{}\n", line);
    fmt::print("passes: {} ({} geometry submissions{})\n", result.stats.at("renderer.passes").get<uint64_t>(),
               result.stats.at("renderer.geometry_submissions").get<uint64_t>(),
               plan.hardware.renderer_port.order == "tile"
                   ? fmt::format(", {} tiles of {} points", result.stats.at("renderer.tiles").get<uint64_t>(),
                                 plan.hardware.renderer_port.tile_points)
                   : std::string());
    for (const std::string& line : renderer_report(*scene_renderer)) fmt::print("{}\n", line);
    fmt::print("wall time: {:.3g} s ({:.3g} s in the renderer, {:.3g} s in the model)\n", result.wall_seconds,
               result.renderer_seconds, model_seconds);
    fmt::print("simulated cycles per second: {:.4g}\n", cycles_per_second);
    std::optional<MeasuredErrors> errors;
    if (plan.master) {
        errors = measure_errors(*scene_renderer, r.cropped(), *plan.master);
        for (const std::string& line : error_lines(*errors)) fmt::print("{}\n", line);
    }

    if (!options.stats.empty()) {
        const nlohmann::json report = {
            {"configuration", configuration},
            {"configuration_hash", hash},
            {"stats", result.stats},
            {"host",
             {{"wall_seconds", result.wall_seconds},
              {"renderer_seconds", result.renderer_seconds},
              {"model_seconds", model_seconds},
              {"simulated_cycles_per_second", cycles_per_second}}},
        };
        write_text_file(options.stats, report.dump(2) + "\n");
        fmt::print("wrote: {}\n", options.stats);
    }
    ExrAttributes attributes = {
        {"scene", info.name},
        {"method", "sim"},
        {"spp_requested", format_number(options.spp)},
        {"spp_shaded", format_number(r.spp())},
        {"sampler", std::string(to_string(plan.sampler))},
        {"seed", std::to_string(options.seed)},
    };
    add_hierarchical_attributes(attributes, plan.params);
    attributes.insert(attributes.end(), {
        {"schedule", ctl::to_string(plan.schedule)},
        {"word_format", plan.hardware.word_format.name()},
        {"config_hash", hash},
        {"cycles", std::to_string(result.reconstruction_cycles)},
        {"width", std::to_string(plan.width)},
        {"height", std::to_string(plan.height)},
        {"version", kHabVersion},
    });
    if (shadow_resolution != 0) attributes.emplace_back("shadow_resolution", std::to_string(shadow_resolution));
    if (renderer_options.coarse_shadow_resolution != 0) {
        attributes.emplace_back("coarse_shadow_resolution", std::to_string(renderer_options.coarse_shadow_resolution));
    }
    write_exr(options.out, r.cropped(), attributes);
    if (!options.png.empty()) {
        write_png_tonemapped(options.png, r.cropped());
        fmt::print("wrote: {}\n", options.png);
    }
    if (!options.flags_png.empty()) {
        write_localization_png(options.flags_png, r);
        fmt::print("wrote: {}\n", options.flags_png);
    }
    fmt::print("wrote: {}\n", options.out);
    if (dump) {
        dump->attributes = attributes;
        write_level_dump(options.dump, *dump);
        fmt::print("wrote: {}\n", options.dump);
    }
    if (!options.report.empty()) {
        ordered_json report = {{"command", "sim"},
                               {"version", kHabVersion},
                               {"scene", info.name},
                               {"width", plan.width},
                               {"height", plan.height},
                               {"method", "controller"},
                               {"sampler", to_string(plan.sampler)},
                               {"seed", options.seed},
                               {"attributes", ordered_json::object()},
                               {"spp_requested", options.spp},
                               {"spp_shaded", r.spp()},
                               {"light_samples", r.shaded_samples},
                               {"primary_spp", r.primary_spp()},
                               {"primary_samples", r.primary_samples},
                               {"wall_seconds", result.wall_seconds},
                               {"parameters", parameters_json(plan.params)},
                               {"details", reconstruction_json(r)},
                               {"configuration_hash", hash},
                               {"cycles", result.cycles},
                               {"cycles_reconstruction", result.reconstruction_cycles},
                               {"stats", result.stats},
                               {"renderer", renderer_json(*scene_renderer)},
                               {"errors", errors ? errors_json(*errors) : ordered_json(nullptr)}};
        for (const auto& [name, value] : attributes) report["attributes"][name] = value;
        write_text_file(options.report, report.dump(2) + "\n");
        fmt::print("wrote: {}\n", options.report);
    }
    if (!options.trace.empty()) fmt::print("wrote: {}\n", options.trace);
    if (!options.chrome_trace.empty()) fmt::print("wrote: {}\n", options.chrome_trace);
    if (window) {
        if (options.view_close || window->should_close()) return validation_outcome(*window);
        fmt::print("the frame is done: the window stays open (keys: 1-6 switch views, H the overlay, Q closes)\n");
        std::fflush(stdout);
        ViewLoopOptions loop;
        loop.level = plan.lattice->levels();
        loop.title = fmt::format("hab sim: {} | done at cycle {}", info.name, result.reconstruction_cycles);
        loop.overlay = overlay;
        return show_views(*window, controller.store().snapshot(-1), plan.width, plan.height, std::nullopt, loop);
    }
    return kExitSuccess;
}

void check_sim_options(const SimOptions& options) {
    const SimPlan plan = plan_sim(options);
    const SceneInfo& info = plan.scene->info;
    scene_sampler(plan.sampler, options.seed, info);
    if (options.view_scale < 0) throw UsageError(fmt::format("--view-scale: must be at least 1, got {}", options.view_scale));
    check_scene_renderer_options(info, scene_renderer_options(options, plan), "");
}

}  // namespace hab::cli

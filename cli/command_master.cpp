// `hab master`: the reference image, pixel by pixel (independent per-pixel sequences) with
// many samples (the paper used 2500).
#include <chrono>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "cli/png_io.hpp"
#include "cli/progress.hpp"
#include "hw_model/baselines.hpp"

namespace hab::cli {

CLI::App* add_master_command(CLI::App& app, MasterOptions& o) {
    CLI::App* command =
        app.add_subcommand("master", "Render a master (reference) image pixel by pixel with many samples");
    command->add_option("--scene", o.scene, "Scene (see `hab scenes`)")->capture_default_str();
    command->add_option("--spp", o.spp, "Samples per pixel (a whole number)")->capture_default_str();
    command->add_option("--sampler", o.sampler, "random | halton | sobol")->capture_default_str();
    command->add_option("--seed", o.seed, "Sampler seed (render's default differs, so samples are not shared)")
        ->check(no_minus_sign())
        ->capture_default_str();
    o.width_option = command->add_option("--width", o.width, "Image width [default: the scene's]");
    o.height_option = command->add_option("--height", o.height, "Image height [default: the scene's]");
    command->add_option("--out", o.out, "Output EXR (float32 RGB)")->capture_default_str();
    command->add_option("--png", o.png, "Also write a tone-mapped sRGB PNG of the master");
    command->add_option("--device", o.device, "Vulkan scenes: device index N, or 'list' [default: a GPU if any, else lavapipe]");
    command->add_option("--splitting", o.splitting, "Vulkan scenes: stratified light samples per sample (splitting)")
        ->capture_default_str();
    return command;
}

int run_master(const MasterOptions& options) {
    if (list_devices_if_asked(options.device)) return kExitSuccess;
    const uint32_t spp = whole_spp(options.spp, "a master");
    const AnalyticSceneEntry& scene = scene_option(options.scene);
    const SamplerKind sampler_kind = sampler_option(options.sampler);
    const SceneInfo& info = scene.info;
    const int width = extent_option("--width", options.width_option, options.width, info.default_width);
    const int height = extent_option("--height", options.height_option, options.height, info.default_height);
    check_out_option(options.out);
    if (!options.png.empty()) check_out_option(options.png, "--png");

    const auto sampler = scene_sampler(sampler_kind, options.seed, info);
    const std::unique_ptr<Renderer> scene_renderer =
        make_scene_renderer(info, sampler, options.device, options.splitting);
    const uint64_t expected_samples =
        static_cast<uint64_t>(spp) * static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
    ProgressRenderer renderer(*scene_renderer, expected_samples, "hab master", progress_terminal());

    const auto start = std::chrono::steady_clock::now();
    const BaselineResult result = render_independent(renderer, width, height, spp);
    const std::chrono::duration<double> wall_time = std::chrono::steady_clock::now() - start;
    renderer.finish();

    fmt::print("scene: {}\n", info.name);
    fmt::print("size: {}x{}\n", width, height);
    fmt::print("method: independent (master)\n");
    fmt::print("sampler: {}, seed {}, {} dimensions\n", to_string(sampler_kind), options.seed, info.sample_dimensions);
    fmt::print("spp shaded: {} ({} samples)\n", format_number(result.spp()), result.shaded_samples);
    for (const std::string& line : renderer_report(*scene_renderer)) fmt::print("{}\n", line);
    fmt::print("wall time: {:.3g} s\n", wall_time.count());

    const ExrAttributes attributes = {
        {"scene", info.name},
        {"method", "master"},
        {"spp_requested", std::to_string(spp)},
        {"spp_shaded", format_number(result.spp())},
        {"sampler", std::string(to_string(sampler_kind))},
        {"seed", std::to_string(options.seed)},
        {"splitting", std::to_string(options.splitting)},
        {"width", std::to_string(width)},
        {"height", std::to_string(height)},
        {"version", kHabVersion},
    };
    write_exr(options.out, result.image, attributes);
    if (!options.png.empty()) {
        write_png_tonemapped(options.png, result.image);
        fmt::print("wrote: {}\n", options.png);
    }
    fmt::print("wrote: {}\n", options.out);
    return kExitSuccess;
}

}  // namespace hab::cli

// `hab master`: the reference image, pixel by pixel (independent per-pixel sequences) with
// many samples (the paper used 2500).
#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "cli/png_io.hpp"
#include "cli/progress.hpp"
#include "cli/report.hpp"
#include "hw_model/baselines.hpp"

namespace hab::cli {

namespace fs = std::filesystem;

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
    command->add_option("--hierarchy", o.hierarchy,
                        "per-light (one master per area light, summed) | single "
                        "[default: per-light when the scene has more than one light]");
    command->add_option("--device", o.device, "Vulkan scenes: device index N, or 'list' [default: a GPU if any, else lavapipe]");
    o.splitting_option =
        command->add_option("--splitting", o.splitting,
                            "Vulkan scenes: stratified light samples per sample (splitting) [default: 1, or the scene file's]");
    command->add_option("--cache", o.cache,
                        "Directory of masters keyed by the scene's content, size, sampler, seed, spp, splitting and "
                        "hierarchy: reuse the one made before, else render and keep it there");
    return command;
}

namespace {

// Everything run_master needs, checked before anything is rendered.
struct MasterPlan {
    uint32_t spp = 0;
    const SceneInfo* info = nullptr;
    SamplerKind sampler = SamplerKind::sobol;
    int width = 0;
    int height = 0;
};

MasterPlan plan_master(const MasterOptions& options) {
    MasterPlan plan;
    plan.spp = whole_spp(options.spp, "a master");
    plan.info = &scene_option(options.scene).info;
    plan.sampler = sampler_option(options.sampler);
    plan.width = extent_option("--width", options.width_option, options.width, plan.info->default_width);
    plan.height = extent_option("--height", options.height_option, options.height, plan.info->default_height);
    check_out_option(options.out);
    if (!options.png.empty()) check_out_option(options.png, "--png");
    if (!options.cache.empty()) {
        std::error_code error;
        fs::create_directories(options.cache, error);
        if (error || !fs::is_directory(options.cache)) {
            throw UsageError("--cache: '" + options.cache + "' is not a directory that can be made (" +
                             (error ? error.message() : std::string("a file of that name exists")) + ")");
        }
        check_out_option((fs::path(options.cache) / "master.exr").string(), "--cache");
    }
    return plan;
}

// Where --cache keeps this master: a file named by the hash of everything its pixels depend on
// (the scene's content, not its file's name: an edited scene, mesh or texture is a new key).
fs::path master_cache_path(const MasterOptions& options, const MasterPlan& plan) {
    const int splitting = splitting_option_value(options.splitting_option, options.splitting);
    const ordered_json key = {{"hab", kHabVersion},
                              {"scene", plan.info->name},
                              {"content", scene_content_key(*plan.info, splitting)},
                              {"width", plan.width},
                              {"height", plan.height},
                              {"sampler", to_string(plan.sampler)},
                              {"seed", options.seed},
                              {"spp", plan.spp},
                              {"splitting", splitting},
                              {"hierarchy", options.hierarchy}};
    std::string name = plan.info->name;
    for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
    }
    return fs::path(options.cache) /
           fmt::format("master-{}-{}x{}-{}spp-{}.exr", name, plan.width, plan.height, plan.spp, fnv1a_hex(key.dump()));
}

// Copies `from` to `to` through a temporary file renamed over it (nothing half-written).
void copy_whole_file(const fs::path& from, const fs::path& to) {
    std::ifstream in(from, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw std::runtime_error("cannot read '" + from.string() + "'");
    write_text_file(to.string(), bytes);
}

}  // namespace

void check_master_options(const MasterOptions& options) {
    const MasterPlan plan = plan_master(options);
    scene_sampler(plan.sampler, options.seed, *plan.info);
    check_scene_renderer_options(*plan.info,
                                 {options.device, splitting_option_value(options.splitting_option, options.splitting)},
                                 options.hierarchy);
}

int run_master(const MasterOptions& options) {
    if (list_devices_if_asked(options.device)) return kExitSuccess;
    const MasterPlan plan = plan_master(options);
    std::optional<fs::path> cached;
    if (!options.cache.empty()) {
        cached = master_cache_path(options, plan);
        if (fs::exists(*cached)) {
            const Image image = read_exr(cached->string());  // a damaged file is an error naming it
            if (image.width != plan.width || image.height != plan.height) {
                throw std::runtime_error(fmt::format("cached master '{}' is {}x{}, not {}x{}: remove it",
                                                     cached->string(), image.width, image.height, plan.width,
                                                     plan.height));
            }
            copy_whole_file(*cached, options.out);
            fmt::print("scene: {}\n", plan.info->name);
            fmt::print("size: {}x{}\n", plan.width, plan.height);
            fmt::print("master: reused from the cache: {}\n", cached->string());
            if (!options.png.empty()) {
                write_png_tonemapped(options.png, image);
                fmt::print("wrote: {}\n", options.png);
            }
            fmt::print("wrote: {}\n", options.out);
            return kExitSuccess;
        }
    }
    const uint32_t spp = plan.spp;
    const SamplerKind sampler_kind = plan.sampler;
    const SceneInfo& info = *plan.info;
    const int width = plan.width;
    const int height = plan.height;

    const auto sampler = scene_sampler(sampler_kind, options.seed, info);
    const std::unique_ptr<Renderer> scene_renderer =
        make_scene_renderer(info, sampler,
                            {options.device, splitting_option_value(options.splitting_option, options.splitting)});
    const uint64_t expected_samples =
        static_cast<uint64_t>(spp) * static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
    // --hierarchy per-light: one master per light (ALGORITHM.md §7), summed.
    const int hierarchies = hierarchies_option(options.hierarchy, *scene_renderer);
    const auto start = std::chrono::steady_clock::now();
    BaselineResult result;
    if (hierarchies == 0) {
        ProgressRenderer renderer(*scene_renderer, expected_samples, "hab master", progress_terminal());
        result = render_independent(renderer, width, height, spp);
        renderer.finish();
    } else {
        std::vector<std::unique_ptr<Renderer>> per_light = light_renderers(*scene_renderer, hierarchies);
        for (int j = 0; j < hierarchies; ++j) {
            ProgressRenderer renderer(*per_light[static_cast<size_t>(j)], expected_samples,
                                      fmt::format("hab master (light {} of {})", j + 1, hierarchies), progress_terminal());
            BaselineResult one = render_independent(renderer, width, height, spp);
            renderer.finish();
            if (j == 0) {
                result = std::move(one);
                continue;
            }
            for (size_t k = 0; k < one.image.pixels.size(); ++k) {
                for (int c = 0; c < kChannels; ++c) result.image.pixels[k][c] += one.image.pixels[k][c];
            }
            result.shaded_samples += one.shaded_samples;
        }
    }
    const std::chrono::duration<double> wall_time = std::chrono::steady_clock::now() - start;

    fmt::print("scene: {}\n", info.name);
    fmt::print("size: {}x{}\n", width, height);
    fmt::print("method: independent (master)\n");
    if (hierarchies > 0) fmt::print("hierarchy: per light ({} masters, summed)\n", hierarchies);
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
    if (cached) {
        fs::create_directories(cached->parent_path());
        copy_whole_file(options.out, *cached);
        fmt::print("cached: {}\n", cached->string());
    }
    return kExitSuccess;
}

}  // namespace hab::cli

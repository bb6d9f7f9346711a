#include <algorithm>
#include <cmath>
#include <bit>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "raster/scene_registry.hpp"
#include "raster/scene_file.hpp"
#include "raster/scene_hash.hpp"
#include "raster/vulkan_renderer.hpp"
#include "shaders/shared_layout.h"

namespace hab::cli {

void check_spp(double spp) {
    constexpr double kMaxSpp = std::numeric_limits<uint32_t>::max();
    if (!std::isfinite(spp) || spp <= 0.0) {
        throw UsageError("--spp: must be a positive number of samples per pixel, got " + format_number(spp));
    }
    if (spp > kMaxSpp) {
        throw UsageError("--spp: " + format_number(spp) + " is more samples per pixel than can be counted (at most " +
                         format_number(kMaxSpp) + ")");
    }
}

uint32_t whole_spp(double spp, const std::string& what_needs_it) {
    check_spp(spp);
    if (spp != std::floor(spp)) {
        throw UsageError("--spp: " + what_needs_it + " takes a whole number of samples per pixel, got " +
                         format_number(spp));
    }
    return static_cast<uint32_t>(spp);
}

SceneRegistry& scene_registry() {
    static SceneRegistry registry;  // the process's scenes: built-ins, and each scene file read once
    return registry;
}

std::vector<const AnalyticSceneEntry*> all_scenes() {
    std::vector<const AnalyticSceneEntry*> scenes;
    for (const SceneSource* source : scene_registry().builtins()) scenes.push_back(&source->entry);
    return scenes;
}

bool list_devices_if_asked(const std::string& device) {
    if (device != "list") return false;
    const std::vector<VulkanDeviceInfo> devices = VulkanContext::list_devices();
    fmt::print("{:>6}  {:<16} {:<9} {}\n", "device", "type", "Vulkan", "name");
    for (const VulkanDeviceInfo& d : devices) {
        fmt::print("{:>6}  {:<16} {:<9} {}{}\n", d.index, d.type,
                   fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
                               VK_API_VERSION_PATCH(d.api_version)),
                   d.name, d.suitable ? "" : " (unusable: " + d.unsuitable_because + ")");
    }
    if (devices.empty()) fmt::print("no Vulkan device\n");
    return true;
}

bool is_scene_file(const std::string& scene) { return SceneRegistry::is_scene_file(scene); }

bool is_vulkan_scene(const SceneInfo& scene) {
    const SceneSource* source = scene_registry().source_of(scene);
    return source != nullptr && source->vulkan();
}

int resolved_shadow_resolution(const SceneInfo& scene, int given, int width, int height) {
    if (given != 0 || !is_vulkan_scene(scene)) return given;  // given for an analytic scene: make_scene_renderer refuses it
    const auto side = static_cast<uint32_t>(std::clamp(std::max(width, height), 64, kMaxShadowResolution));
    return static_cast<int>(std::bit_ceil(side));
}

int resolved_coarse_shadow_resolution(const SceneInfo& scene, const std::string& given, int full) {
    if (!is_vulkan_scene(scene)) {
        if (!given.empty()) {
            throw UsageError("--coarse-shadow-resolution: scene '" + scene.name +
                             "' is an analytic scene; shadow maps are for the Vulkan scenes");
        }
        return 0;
    }
    // N >= R changes no level: "off", so that files and configurations say nothing of it.
    if (given.empty()) return kDefaultCoarseShadowResolution >= full ? 0 : kDefaultCoarseShadowResolution;
    if (given == "off") return 0;
    char* end = nullptr;
    const long v = std::strtol(given.c_str(), &end, 10);
    if (end == given.c_str() || *end != '\0' || v < 1 || v > kMaxShadowResolution) {
        throw UsageError(fmt::format("--coarse-shadow-resolution: expected 'off' or 1 to {} texels, got '{}'",
                                     kMaxShadowResolution, given));
    }
    if (v > full) {
        throw UsageError(fmt::format("--coarse-shadow-resolution: {} texels exceeds the full-resolution level's {} "
                                     "(--shadow-resolution or its default)", v, full));
    }
    return v >= full ? 0 : static_cast<int>(v);
}

namespace {

// What make_scene_renderer checks before it makes anything (the device and the splitting for
// the scene): nullptr for an analytic scene, else the Vulkan scene's source, with the device
// chosen in `options`.
const SceneSource* checked_vulkan_scene(const SceneInfo& scene, const SceneRendererOptions& given,
                                          VulkanRendererOptions& options) {
    const std::string& device = given.device;
    const int splitting = given.splitting;
    const SceneSource* source = scene_registry().source_of(scene);
    if (source == nullptr || !source->vulkan()) {
        if (!device.empty()) {
            throw UsageError("--device: scene '" + scene.name + "' is an analytic scene rendered on the CPU");
        }
        if (splitting > 1) {
            throw UsageError("--splitting: scene '" + scene.name + "' is an analytic scene; splitting is for the Vulkan scenes");
        }
        if (given.shadow_resolution != 0) {
            throw UsageError("--shadow-resolution: scene '" + scene.name +
                             "' is an analytic scene; shadow maps are for the Vulkan scenes");
        }
        return nullptr;
    }
    if (given.shadow_resolution < 0 || given.shadow_resolution > kMaxShadowResolution) {
        throw UsageError(fmt::format("--shadow-resolution: must be 1 to {} texels, got {}", kMaxShadowResolution,
                                     given.shadow_resolution));
    }
    if (given.shadow_resolution > 0) options.shadow_resolution = static_cast<uint32_t>(given.shadow_resolution);
    options.coarse_shadow_resolution = static_cast<uint32_t>(given.coarse_shadow_resolution);
    if (!device.empty()) {
        char* end = nullptr;
        const long index = std::strtol(device.c_str(), &end, 10);
        if (end == device.c_str() || *end != '\0' || index < 0 || index > 1000) {
            throw UsageError("--device: expected a device index or 'list', got '" + device + "'");
        }
        options.context.device = static_cast<int>(index);
    }
    try {
        source->check_splitting(splitting);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--splitting: ") + error.what());
    }
    return source;
}

// --hierarchy for a scene with `lights` area lights of its own (0: an analytic scene).
int hierarchies_for(const std::string& hierarchy, int lights, const std::string& scene_name) {
    if (hierarchy.empty()) return lights > 1 ? lights : 0;
    if (hierarchy == "single") return 0;
    if (hierarchy != "per-light") {
        throw UsageError("--hierarchy: unknown value '" + hierarchy + "' (known: per-light, single)");
    }
    if (lights < 1) {
        throw UsageError("--hierarchy per-light: scene '" + scene_name + "' has no area lights of its own");
    }
    return lights;
}

}  // namespace

void add_shadow_resolution_option(CLI::App* command, int& value, std::string& coarse) {
    command->add_option("--coarse-shadow-resolution", coarse,
                        fmt::format("Vulkan scenes: a coarse lattice level (stride s pixels) gets shadow cube faces "
                                    "of max(N, R / s) texels, R the --shadow-resolution; pixel lists and the "
                                    "full-resolution level keep R; 'off': every pass R [default: {}]",
                                    kDefaultCoarseShadowResolution == 0
                                        ? std::string("off")
                                        : std::to_string(kDefaultCoarseShadowResolution)));
    const CLI::Validator in_range(
        [](std::string& text) {
            char* end = nullptr;
            const long v = std::strtol(text.c_str(), &end, 10);
            const bool ok = end != text.c_str() && *end == '\0' && v >= 1 && v <= kMaxShadowResolution;
            return ok ? std::string() : fmt::format("must be 1 to {} texels, got {}", kMaxShadowResolution, text);
        },
        "1.." + std::to_string(kMaxShadowResolution));
    command->add_option("--shadow-resolution", value,
                        fmt::format("Vulkan scenes: texels per side of each shadow cube face, 1 to {} (a shadow "
                                    "pass costs about its square) [default: the image's larger side rounded up to "
                                    "a power of two, 64 to {}]",
                                    kMaxShadowResolution, kMaxShadowResolution))
        ->check(in_range);
}

std::unique_ptr<Renderer> make_scene_renderer(const SceneInfo& scene, std::shared_ptr<const Sampler> sampler,
                                              const SceneRendererOptions& given) {
    VulkanRendererOptions options;
    checked_vulkan_scene(scene, given, options);
    const SceneSource* source = scene_registry().source_of(scene);
    if (source == nullptr) return make_analytic_scene(scene.name, std::move(sampler));  // an info no registry holds
    return source->make_renderer(std::move(sampler), options, given.splitting);
}

int scene_lights(const SceneInfo& scene) {
    VulkanRendererOptions unused;
    const SceneSource* source = checked_vulkan_scene(scene, {}, unused);
    return source == nullptr ? 0 : static_cast<int>(source->triangles->lights.size());
}

std::string scene_content_key(const SceneInfo& scene, int splitting) {
    VulkanRendererOptions unused;
    const SceneSource* source = checked_vulkan_scene(scene, {"", splitting, 0}, unused);
    if (source == nullptr) return "analytic-" + scene.name;
    return hab::scene_content_key(source->drawn(splitting));
}

int check_scene_renderer_options(const SceneInfo& scene, const SceneRendererOptions& given,
                                 const std::string& hierarchy) {
    VulkanRendererOptions options;
    const SceneSource* source = checked_vulkan_scene(scene, given, options);
    return hierarchies_for(hierarchy, source != nullptr ? static_cast<int>(source->triangles->lights.size()) : 0,
                           scene.name);
}

int splitting_option_value(const CLI::Option* option, int value) {
    const bool given = option != nullptr ? option->count() > 0 : value != 1;
    if (given && value < 1) {
        throw UsageError(fmt::format("--splitting: must be 1 to {} light samples, got {}", HAB_MAX_SPLITTING, value));
    }
    return given ? value : 0;
}

int hierarchies_option(const std::string& hierarchy, const Renderer& renderer) {
    const auto* vulkan = dynamic_cast<const VulkanRenderer*>(&renderer);
    return hierarchies_for(hierarchy, vulkan != nullptr ? vulkan->light_count() : 0, renderer.scene().name);
}

std::vector<std::unique_ptr<Renderer>> light_renderers(Renderer& renderer, int lights) {
    auto& vulkan = dynamic_cast<VulkanRenderer&>(renderer);
    std::vector<std::unique_ptr<Renderer>> out;
    for (int j = 0; j < lights; ++j) out.push_back(std::make_unique<VulkanLightRenderer>(vulkan, j));
    return out;
}

PerLightSum sum_per_light(const std::vector<Reconstruction>& per_light) {
    PerLightSum sum;
    for (const Reconstruction& r : per_light) {
        const Image image = r.cropped();
        if (sum.image.pixels.empty()) {
            sum.image = image;
        } else {
            for (size_t k = 0; k < image.pixels.size(); ++k) {
                for (int c = 0; c < kChannels; ++c) sum.image.pixels[k][c] += image.pixels[k][c];
            }
        }
        sum.shaded_samples += r.shaded_samples;
        sum.failsafe_extra_samples += r.failsafe_extra_samples;
        const auto flags = r.flag_counts();
        for (size_t f = 0; f < flags.size(); ++f) sum.flags[f] += flags[f];
        for (const uint8_t bits : r.reasons) {
            for (size_t b = 0; b < sum.reasons.size(); ++b) sum.reasons[b] += (bits & kLocalizationReasons[b].bit) != 0;
        }
        sum.per_light_localized.push_back(flags[static_cast<size_t>(PointFlag::local)] +
                                          flags[static_cast<size_t>(PointFlag::failsafe)]);
    }
    return sum;
}

std::vector<std::string> renderer_report(const Renderer& renderer) {
    const auto* vulkan = dynamic_cast<const VulkanRenderer*>(&renderer);
    if (vulkan == nullptr) return {};
    const VulkanRenderStats& s = vulkan->stats();
    const VulkanDeviceInfo& d = vulkan->context().device_info();
    std::vector<std::string> lines = {fmt::format("vulkan device: {} ({}, device {})", d.name, d.type, d.index),
            fmt::format("vulkan passes: {} ({} shadow cubes, {} submissions)", s.passes, s.shadow_passes,
                        s.submissions),
            fmt::format("vulkan shadow cubes per light: {} (faces of {}x{} texels{})",
                        fmt::join(s.shadow_passes_per_light, " "), vulkan->shadow_resolution(),
                        vulkan->shadow_resolution(),
                        s.shadow_passes_per_resolution.size() > 1 ? " at full resolution" : ""),
            fmt::format("non-finite samples replaced by 0: {}", s.nonfinite_samples)};
    if (s.shadow_passes_per_resolution.size() > 1) {  // coarse levels' smaller cubes
        std::string parts;
        for (auto it = s.shadow_passes_per_resolution.rbegin(); it != s.shadow_passes_per_resolution.rend(); ++it) {
            parts += fmt::format("{}{}x{}: {}", parts.empty() ? "" : ", ", it->first, it->first, it->second);
        }
        lines.insert(lines.begin() + 3, "vulkan shadow cubes per face resolution: " + parts);
    }
    if (vulkan->context().validation_enabled()) {
        const std::vector<std::string> messages = vulkan->context().validation_messages();
        lines.push_back(fmt::format("vulkan validation messages: {}", messages.size()));
        for (const std::string& m : messages) lines.push_back("  " + m);
    }
    return lines;
}

const AnalyticSceneEntry& scene_option(const std::string& name) {
    try {
        return scene_registry().find(name).entry;
    } catch (const SceneFileError& error) {
        throw UsageError(std::string("--scene: ") + error.what());
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--scene: ") + error.what());
    }
}

SamplerKind sampler_option(const std::string& name) {
    try {
        return parse_sampler_kind(name);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--sampler: ") + error.what());
    }
}

int extent_option(const char* option_name, const CLI::Option* option, int value, int scene_default) {
    if (option == nullptr || option->count() == 0) return scene_default;
    if (value < 1) throw UsageError(fmt::format("{}: must be at least 1 pixel, got {}", option_name, value));
    return value;
}

RgbT<double> parse_thresholds(const std::string& text) {
    const auto bad = [&](const std::string& problem) {
        return UsageError("--thresholds '" + text + "': " + problem +
                          " (expected three comma-separated non-negative numbers r,g,b; 'inf' is allowed)");
    };
    RgbT<double> thresholds;
    size_t begin = 0;
    for (int channel = 0; channel < kChannels; ++channel) {
        const size_t comma = text.find(',', begin);
        const bool last = channel == kChannels - 1;
        if (last && comma != std::string::npos) throw bad("more than three values");
        if (!last && comma == std::string::npos) throw bad("fewer than three values");
        const std::string field = text.substr(begin, last ? std::string::npos : comma - begin);
        char* end = nullptr;
        const double value = std::strtod(field.c_str(), &end);
        if (field.empty() || end == field.c_str() || *end != '\0') throw bad("'" + field + "' is not a number");
        if (std::isnan(value) || value < 0.0) throw bad("'" + field + "' is not a non-negative number");
        thresholds[channel] = value;
        begin = comma + 1;
    }
    return thresholds;
}

std::shared_ptr<const Sampler> scene_sampler(SamplerKind kind, uint64_t seed, const SceneInfo& scene) {
    try {
        return make_sampler(kind, seed, scene.sample_dimensions);
    } catch (const std::invalid_argument& error) {
        throw UsageError(fmt::format("--sampler {}: scene '{}' needs {} sample dimensions: {}", to_string(kind),
                                     scene.name, scene.sample_dimensions, error.what()));
    }
}

CLI::Validator no_minus_sign() {
    return CLI::Validator(
        [](std::string& text) {
            return text.find('-') == std::string::npos ? std::string() : "must not be negative, got " + text;
        },
        "NON-NEGATIVE");
}

void check_out_option(const std::string& path, const char* option_name) {
    try {
        check_output_path(path);
    } catch (const std::runtime_error& error) {
        throw std::runtime_error(std::string(option_name) + ": " + error.what());
    }
}

std::string format_number(double value) { return fmt::format("{}", value); }

std::string format_thresholds(const RgbT<double>& thresholds) {
    return fmt::format("{},{},{}", thresholds[0], thresholds[1], thresholds[2]);
}

}  // namespace hab::cli

namespace hab::cli {

ViewMode view_option(const std::string& name, const std::string& master) {
    ViewMode mode;
    try {
        mode = parse_view_mode(name);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--view: ") + error.what());
    }
    if (mode == ViewMode::error && master.empty()) throw UsageError("--view error: needs --master");
    return mode;
}

}  // namespace hab::cli

namespace hab::cli {

std::optional<Image> master_option(const std::string& path, int width, int height) {
    if (path.empty()) return std::nullopt;
    Image master;
    try {
        master = read_exr(path);
    } catch (const std::runtime_error& error) {
        throw std::runtime_error(std::string("--master: ") + error.what());
    }
    if (master.width != width || master.height != height) {
        throw std::runtime_error(
            fmt::format("--master '{}' is {}x{} but the render is {}x{}", path, master.width, master.height, width, height));
    }
    return master;
}

void require_scene_supports(const HierarchicalParams& p, const SceneInfo& scene) {
    if (p.demodulate && !scene.splits_shading) {
        throw UsageError("--demodulate: scene '" + scene.name + "': its shader does not split Ls = Le + rho D");
    }
    if (p.geometry_criterion && !scene.primary_passes) {
        throw UsageError("--geometry-criterion: scene '" + scene.name + "' gives no primary passes");
    }
}

std::optional<int> samples_option(const char* option, const std::string& text, double spp) {
    constexpr double kMaxCount = 2.0e9;
    if (text.empty()) return std::nullopt;
    const bool multiple = text.back() == 'x';
    const std::string number = multiple ? text.substr(0, text.size() - 1) : text;
    char* end = nullptr;
    const double v = std::strtod(number.c_str(), &end);
    const bool parsed = !number.empty() && end == number.c_str() + number.size() && std::isfinite(v);
    const std::string expected = fmt::format("{}: expected a count of samples or a positive multiple of the spp such as 4x, got '{}'",
                                             option, text);
    if (multiple) {
        if (!parsed || !(v > 0.0)) throw UsageError(expected);
        return static_cast<int>(std::max(1.0, std::round(std::min(v * spp, kMaxCount))));
    }
    if (!parsed || v != std::floor(v)) throw UsageError(expected);
    if (v < 0.0) throw UsageError(fmt::format("{}: must be a non-negative number of samples, got {}", option, text));
    if (v > kMaxCount) throw UsageError(fmt::format("{}: {} samples is more than can be counted", option, text));
    return static_cast<int>(v);
}

int n_fail_option(const std::string& text, double spp) {
    // The paper's measurements fix N_fail = N.
    return samples_option("--nfail", text, spp).value_or(static_cast<int>(std::max(1.0, std::round(std::min(spp, 2.0e9)))));
}

void add_hierarchical_options(CLI::App* command, HierarchicalOptions& o, const std::string& note) {
    command->add_option("--alpha", o.alpha, "Level weight exponent: w_l = 2^(alpha l)" + note)->capture_default_str();
    command->add_option("--levels", o.levels, "Hierarchy depth m: tiles of 2^m pixels" + note)->capture_default_str();
    command->add_option("--nfail", o.n_fail,
                        "Failsafe samples N_fail of a localized point: a count, or a multiple of the spp such as 4x" +
                            note + fmt::format(" [default: {}; with --paper max(1, round(spp))]", kDefaultNfail));
    command->add_option("--thresholds", o.thresholds, "Per-channel contrast thresholds T as r,g,b ('inf' allowed)")
        ->capture_default_str();
    command->add_option("--t1-scale", o.t1_scale, "T1 = t1-scale * T" + note)->capture_default_str();
    command->add_option("--t2-scale", o.t2_scale, "T2 = t2-scale * T" + note)->capture_default_str();
    command->add_flag("--propagate-localization", o.propagate_localization,
                      "Levels with N_l = 0: a localized neighbour localizes the point" + note);
    o.lmax_option = command->add_option(
        "--lmax", o.lmax, "Valid range [0, L_max] of the values the hierarchy runs on" + note +
                              " [default: the scene's bound on radiance, or on D with --demodulate]");
    command->add_option("--level-samples", o.level_samples,
                        "N_l of each level: formula (ALGORITHM.md 3) or pow2 (the formula's N_l floored to a power "
                        "of two, a net prefix of the shared stream: hab's extension, docs/design.md)" +
                            note + " [default: pow2, formula with --paper or --levels 0]");
    command->add_flag("--paper", o.paper,
                      "The paper's method (ALGORITHM.md 5 exactly): no geometry criterion, no demodulation and "
                      "N_fail = N, unless those options are given" + note);
    command->add_flag("--geometry-criterion", o.geometry_on,
                      "Criterion 4: localize where the Z pyramid of the primary passes sees an object edge, a crease "
                      "or a depth step (ALGORITHM.md 9) [default: on for the hierarchical method, off with --paper]");
    command->add_flag("--no-geometry-criterion", o.geometry_off, "Criterion 4 off");
    command->add_flag("--surface-predictor", o.surface_on,
                      "Where criterion 4 fires, predict the point from its neighbours on its own surface (same object, "
                      "normal within T_n, 1/z within T_z) instead of localizing it; needs the geometry criterion "
                      "(hab's extension, docs/design.md) [default: on with the geometry criterion, off with --paper]");
    command->add_flag("--no-surface-predictor", o.surface_off, "The surface predictor off");
    command->add_flag("--shared-zeros", o.shared_zeros_on,
                      "Criterion 3 does not fire where p and its neighbours have the same number of all-zero samples "
                      "(light samples below a plane's horizon: the same for the whole plane); hab's extension, "
                      "docs/design.md [default: on for the hierarchical method with levels, off with --paper]");
    command->add_flag("--no-shared-zeros", o.shared_zeros_off, "The shared-zeros exemption of criterion 3 off");
    command->add_flag("--demodulate", o.demodulate_on,
                      "Run the hierarchy (or the accumulation buffer) on the reflected light D and output Le + albedo "
                      "* D where D is predicted (ALGORITHM.md 10) [default: on for the hierarchical method, off with "
                      "--paper and for accum]");
    command->add_flag("--no-demodulate", o.demodulate_off, "Demodulated shading off");
    command->add_option("--primary-spp", o.primary_spp,
                        "Primary passes N_g (depth, normal, object, albedo per pixel) for --geometry-criterion and "
                        "--demodulate: a count, or a multiple of the spp such as 1x [default: 16 with the surface "
                        "predictor, else 4]");
    command->add_option("--tn", o.normal_threshold, "Criterion 4: normal-cone threshold T_n in degrees" + note)
        ->capture_default_str();
    command->add_option("--tz", o.depth_threshold, "Criterion 4: relative 1/z threshold T_z" + note)->capture_default_str();
    command->add_option("--emitter-edge-samples", o.emitter_edge_samples,
                        "N_e primary samples for each pixel beside an emitter's edge, whose emission term then comes "
                        "from them (unbiased; needs --demodulate; hab's extension, docs/design.md): off, a count, or a "
                        "multiple of the spp such as 16x" + note +
                            fmt::format(" [default: {} for the hierarchical method when it demodulates and the scene "
                                        "gives primary passes; off with --paper, --no-demodulate, --levels 0 and for "
                                        "accum]",
                                        kDefaultEmitterEdgeSamples));
}

HierarchicalParams hierarchical_params_option(const HierarchicalOptions& o, double spp, const SceneInfo& scene,
                                              bool hierarchical) {
    if (o.geometry_on && o.geometry_off) throw UsageError("--geometry-criterion and --no-geometry-criterion: give one");
    if (o.demodulate_on && o.demodulate_off) throw UsageError("--demodulate and --no-demodulate: give one");
    if (o.surface_on && o.surface_off) throw UsageError("--surface-predictor and --no-surface-predictor: give one");
    if (o.shared_zeros_on && o.shared_zeros_off) throw UsageError("--shared-zeros and --no-shared-zeros: give one");
    for (const auto& [option, value] : {std::pair{"--alpha", o.alpha}, std::pair{"--t1-scale", o.t1_scale},
                                        std::pair{"--t2-scale", o.t2_scale}}) {
        if (!std::isfinite(value) || value < 0.0) {
            throw UsageError(fmt::format("{}: must be a finite non-negative number, got {}", option, value));
        }
    }
    if (o.levels < 0 || o.levels > Lattice::kMaxLevels) {
        throw UsageError(fmt::format("--levels: must be in [0, {}], got {}", Lattice::kMaxLevels, o.levels));
    }
    const std::optional<int> primary_spp_given = samples_option("--primary-spp", o.primary_spp, spp);
    if (primary_spp_given && *primary_spp_given < 1) {
        throw UsageError(fmt::format("--primary-spp: must be at least 1 primary pass, got '{}'", o.primary_spp));
    }
    if (std::isnan(o.normal_threshold) || o.normal_threshold < 0.0 || o.normal_threshold > 180.0) {
        throw UsageError(fmt::format("--tn: must be 0 to 180 degrees, got {}", o.normal_threshold));
    }
    if (std::isnan(o.depth_threshold) || o.depth_threshold < 0.0) {
        throw UsageError(fmt::format("--tz: must be a non-negative number ('inf' allowed), got {}", o.depth_threshold));
    }
    // (m = 0 is the accumulation buffer on the hierarchy's machinery: its N stays the budget.)
    const std::string level_samples =
        o.level_samples.empty() ? (o.paper || o.levels == 0 ? "formula" : "pow2") : o.level_samples;
    if (level_samples != "formula" && level_samples != "pow2") {
        throw UsageError("--level-samples: expected formula or pow2, got '" + o.level_samples + "'");
    }
    HierarchicalParams p;
    p.power_of_two_levels = hierarchical && level_samples == "pow2";
    p.thresholds = parse_thresholds(o.thresholds);
    p.spp = spp;
    p.alpha = o.alpha;
    p.levels = o.levels;
    p.n_fail = n_fail_option(o.n_fail.empty() ? std::string(o.paper ? kPaperNfail : kDefaultNfail) : o.n_fail, spp);
    p.t1_scale = o.t1_scale;
    p.t2_scale = o.t2_scale;
    const bool lmax_given = o.lmax_option != nullptr && o.lmax_option->count() > 0;
    if (lmax_given && !(o.lmax > 0.0)) {
        throw UsageError("--lmax: must be a positive radiance bound ('inf' allowed), got " + format_number(o.lmax));
    }
    const bool method_default = hierarchical && !o.paper;
    p.geometry_criterion = o.geometry_on || (method_default && !o.geometry_off);
    p.demodulate = o.demodulate_on || (method_default && !o.demodulate_off);
    if (o.surface_on && !p.geometry_criterion) {
        throw UsageError("--surface-predictor: needs the geometry criterion (it acts where criterion 4 fires), which is "
                         "off here (--no-geometry-criterion, --paper or a method without it)");
    }
    // On by default wherever the geometry criterion is on by default or given.
    p.surface_predictor = o.surface_on || (p.geometry_criterion && !o.surface_off && !o.paper);
    p.primary_spp = static_cast<uint32_t>(
        primary_spp_given.value_or(p.surface_predictor ? kDefaultPrimarySpp : kDefaultPrimarySppWithoutSurface));
    p.normal_threshold = o.normal_threshold;
    p.depth_threshold = o.depth_threshold;
    const double scene_bound = static_cast<double>(p.demodulate ? scene.reflected_bound : scene.radiance_bound);
    p.radiance_bound = lmax_given ? o.lmax : scene_bound;
    p.propagate_localization = o.propagate_localization;
    // (m = 0 decides nothing: its records keep their bytes.)
    p.shared_zeros = o.shared_zeros_on || (method_default && !o.shared_zeros_off && o.levels > 0);
    if (o.emitter_edge_samples.empty()) {
        // Not given: the default where the hierarchy's defaults hold (a default, not a clamp:
        // off wherever the option would be refused or the method is not the default one).
        if (method_default && p.demodulate && scene.primary_passes && o.levels > 0) {
            p.emitter_edge_samples = static_cast<uint32_t>(kDefaultEmitterEdgeSamples);
        }
    } else if (o.emitter_edge_samples != "off") {
        const std::optional<int> n_e = samples_option("--emitter-edge-samples", o.emitter_edge_samples, spp);
        if (!n_e || *n_e < 1) {
            throw UsageError(fmt::format("--emitter-edge-samples: must be off or at least 1 primary sample, got '{}'",
                                         o.emitter_edge_samples));
        }
        if (!scene.primary_passes) {
            throw UsageError("--emitter-edge-samples: scene '" + scene.name + "' gives no primary passes");
        }
        if (hierarchical && !p.demodulate) {
            throw UsageError("--emitter-edge-samples: the hierarchical method needs demodulation for it (it replaces "
                             "the emission term of a pixel's output), which is off here (--no-demodulate or --paper)");
        }
        p.emitter_edge_samples = static_cast<uint32_t>(*n_e);
    }
    return p;
}

}  // namespace hab::cli

namespace hab::cli {

ctl::ControllerConfig hardware_option(const std::string& path) {
    // A directory opens as a stream and then fails to read with a message naming nothing.
    if (std::filesystem::is_directory(path)) throw std::runtime_error("--hw " + path + ": is a directory, not a configuration file");
    try {
        return ctl::load_config(path);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--hw ") + error.what());
    } catch (const std::runtime_error& error) {
        throw std::runtime_error(std::string("--hw ") + error.what());
    }
}

}  // namespace hab::cli

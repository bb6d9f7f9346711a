// `hab render`: one image of an analytic scene by the hierarchical method or a baseline.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"
#include "cli/png_io.hpp"
#include "cli/progress.hpp"
#include "cli/report.hpp"
#include "hw_model/baselines.hpp"
#include "hw_model/golden_model.hpp"

#include <fmt/ranges.h>

namespace hab::cli {
namespace {

enum class Method { hierarchical, accum, independent, adaptive };

Method parse_method(const std::string& name) {
    if (name == "hierarchical") return Method::hierarchical;
    if (name == "accum") return Method::accum;
    if (name == "independent") return Method::independent;
    if (name == "adaptive") return Method::adaptive;
    throw UsageError("--method: unknown method '" + name + "' (known: hierarchical, accum, independent, adaptive)");
}

enum class Precision { fp64, fp32 };

Precision parse_precision(const std::string& name) {
    if (name == "fp64") return Precision::fp64;
    if (name == "fp32") return Precision::fp32;
    throw UsageError("--precision: unknown precision '" + name + "' (known: fp64, fp32)");
}

// Everything run_render needs, checked before anything is rendered.
struct RenderPlan {
    Method method = Method::hierarchical;
    Precision precision = Precision::fp64;
    const AnalyticSceneEntry* scene = nullptr;
    SamplerKind sampler = SamplerKind::sobol;
    int width = 0;
    int height = 0;
    HierarchicalParams params;      // hierarchical (thresholds: adaptive too)
    std::optional<Lattice> lattice;  // hierarchical
    uint32_t whole_spp = 0;         // baselines
    std::optional<Image> master;
};

const char* method_name(Method method) {
    switch (method) {
        case Method::hierarchical: return "hierarchical";
        case Method::accum: return "accum";
        case Method::independent: return "independent";
        case Method::adaptive: return "adaptive";
    }
    return "?";
}

RenderPlan plan_render(const RenderOptions& options) {
    RenderPlan plan;
    check_spp(options.spp);
    plan.method = parse_method(options.method);
    plan.precision = parse_precision(options.precision);
    plan.scene = &scene_option(options.scene);
    plan.sampler = sampler_option(options.sampler);
    const SceneInfo& info = plan.scene->info;
    plan.width = extent_option("--width", options.width_option, options.width, info.default_width);
    plan.height = extent_option("--height", options.height_option, options.height, info.default_height);

    plan.params = hierarchical_params_option(options.hierarchical, options.spp, info, plan.method == Method::hierarchical);
    const HierarchicalParams& params = plan.params;

    if (plan.method == Method::hierarchical) {
        try {
            validate(params);
            plan.lattice.emplace(plan.width, plan.height, params.levels);
        } catch (const std::invalid_argument& error) {
            throw UsageError(error.what());
        }
    } else {
        plan.whole_spp = whole_spp(options.spp, std::string("method ") + method_name(plan.method));
    }

    const HierarchicalOptions& h = options.hierarchical;
    if (h.demodulate_on && plan.method != Method::hierarchical && plan.method != Method::accum) {
        throw UsageError("--demodulate: for the hierarchical method and the accumulation buffer (accum), not " +
                         options.method);
    }
    if (h.geometry_on && plan.method != Method::hierarchical) {
        throw UsageError("--geometry-criterion: criterion 4 is the hierarchical method's, not " + options.method + "'s");
    }
    if (params.emitter_edge_samples > 0 && plan.method != Method::hierarchical && plan.method != Method::accum) {
        throw UsageError("--emitter-edge-samples: for the hierarchical method and the accumulation buffer (accum), not " +
                         options.method);
    }
    if (h.paper && plan.method != Method::hierarchical) {
        throw UsageError("--paper: the paper's hierarchical method, not " + options.method);
    }
    require_scene_supports(plan.params, info);
    if (!options.dump.empty() && plan.method != Method::hierarchical) {
        throw UsageError("--dump: the per-level dump needs --method hierarchical");
    }
    if (!options.flags_png.empty() && plan.method != Method::hierarchical) {
        throw UsageError("--flags-png: the localization map needs --method hierarchical");
    }
    if (!std::isfinite(options.exposure) || options.exposure <= 0.0) {
        throw UsageError(fmt::format("--exposure: must be a positive number, got {}", options.exposure));
    }
    check_out_option(options.out);
    if (!options.png.empty()) check_out_option(options.png, "--png");
    if (!options.flags_png.empty()) check_out_option(options.flags_png, "--flags-png");
    if (!options.dump.empty()) check_out_option(options.dump, "--dump");
    if (!options.report.empty()) check_out_option(options.report, "--report");
    plan.master = master_option(options.master, plan.width, plan.height);
    return plan;
}

// Samples the estimation passes draw (the failsafe's extra samples come on top).
uint64_t expected_hierarchical_samples(const Lattice& lattice, const HierarchicalParams& params) {
    const std::vector<uint32_t> drawn = samples_drawn_per_level(samples_per_level(lattice, params));
    uint64_t total = 0;
    int64_t coarser_points = 0;
    for (int level = 0; level <= lattice.levels(); ++level) {
        const int64_t points = lattice.points(level);
        total += static_cast<uint64_t>(points - coarser_points) * drawn[static_cast<size_t>(level)];
        coarser_points = points;
    }
    return total;
}

struct Outcome {
    Image image;
    uint64_t shaded_samples = 0;   // light samples
    uint64_t primary_samples = 0;  // pixels of primary passes (ALGORITHM.md §11)
    double spp_shaded = 0.0;
    std::vector<std::string> report;  // method-specific lines
    ordered_json details = ordered_json::object();  // the same, typed, for --report
    std::optional<Reconstruction> reconstruction;  // hierarchical
};

Outcome run_hierarchical(Renderer& renderer, const RenderPlan& plan) {
    const Lattice& lattice = *plan.lattice;
    Reconstruction reconstruction = plan.precision == Precision::fp64
                                        ? reconstruct_hierarchical<double>(renderer, lattice, plan.params)
                                        : reconstruct_hierarchical<float>(renderer, lattice, plan.params);
    Outcome outcome{reconstruction.cropped(), reconstruction.shaded_samples, reconstruction.primary_samples,
                    reconstruction.spp(), reconstruction_lines(reconstruction), reconstruction_json(reconstruction),
                    std::nullopt};
    outcome.reconstruction = std::move(reconstruction);
    return outcome;
}

Outcome run_baseline(Renderer& renderer, const RenderPlan& plan);

// --hierarchy per-light (ALGORITHM.md §7): one run (hierarchy, or baseline) per light on that
// light's integral alone; the images, point counts and costs are summed.
Outcome run_per_light(Renderer& scene_renderer, int lights, const RenderPlan& plan, uint64_t expected_samples) {
    std::vector<std::unique_ptr<Renderer>> per_light = light_renderers(scene_renderer, lights);
    std::vector<Reconstruction> reconstructions;
    Outcome outcome{Image(plan.width, plan.height), 0, 0, 0.0, {}, ordered_json::object(), std::nullopt};
    std::vector<std::string> light_lines;
    ordered_json light_details = ordered_json::array();
    for (int j = 0; j < lights; ++j) {
        ProgressRenderer renderer(*per_light[static_cast<size_t>(j)], expected_samples,
                                  fmt::format("hab render (light {} of {})", j + 1, lights), progress_terminal());
        Outcome one = plan.method == Method::hierarchical ? run_hierarchical(renderer, plan) : run_baseline(renderer, plan);
        renderer.finish();
        for (size_t k = 0; k < one.image.pixels.size(); ++k) {
            for (int c = 0; c < kChannels; ++c) outcome.image.pixels[k][c] += one.image.pixels[k][c];
        }
        outcome.shaded_samples += one.shaded_samples;
        outcome.primary_samples += one.primary_samples;
        outcome.spp_shaded += one.spp_shaded;
        for (const std::string& line : one.report) light_lines.push_back(fmt::format("light {}: {}", j, line));
        light_details.push_back(one.details);
        if (one.reconstruction) reconstructions.push_back(std::move(*one.reconstruction));
    }
    outcome.report.push_back(fmt::format("hierarchy: per light ({} hierarchies, images summed)", lights));
    outcome.details["hierarchies"] = lights;
    if (plan.method == Method::hierarchical) {
        const PerLightSum sum = sum_per_light(reconstructions);
        outcome.image = sum.image;  // the same sum, in light order
        const double padded = static_cast<double>(plan.lattice->padded_pixels()) * lights;
        std::string shares;
        for (int flag = 0; flag < kPointFlagCount; ++flag) {
            const uint64_t count = sum.flags[static_cast<size_t>(flag)];
            shares += fmt::format("{}{} {:.2f}% ({})", flag == 0 ? "" : ", ", to_string(static_cast<PointFlag>(flag)),
                                  100.0 * static_cast<double>(count) / padded, count);
        }
        outcome.report.push_back(fmt::format("failsafe extra samples (all lights): {}", sum.failsafe_extra_samples));
        outcome.report.push_back(
            fmt::format("points ({} padded x {} lights): {}", plan.lattice->padded_pixels(), lights, shares));
        std::string reasons;
        for (size_t b = 0; b < kLocalizationReasons.size(); ++b) {
            reasons += fmt::format("{}{} {}", reasons.empty() ? "" : ", ", kLocalizationReasons[b].label, sum.reasons[b]);
        }
        outcome.report.push_back("localization reasons (points, all lights): " + reasons);
        outcome.report.push_back(fmt::format("localized points per light: {}", fmt::join(sum.per_light_localized, " ")));
        outcome.details.update(summed_counts_json(reconstructions));
        outcome.details["padded_points"] = plan.lattice->padded_pixels() * lights;
        outcome.details["failsafe_extra_samples"] = sum.failsafe_extra_samples;
    }
    outcome.details["lights"] = light_details;
    outcome.report.insert(outcome.report.end(), light_lines.begin(), light_lines.end());
    return outcome;
}

Outcome run_baseline(Renderer& renderer, const RenderPlan& plan) {
    BaselineResult result;
    switch (plan.method) {
        case Method::accum:
            if (plan.params.demodulate) {
                result = render_accumulation_buffer_demodulated(renderer, plan.width, plan.height, plan.whole_spp,
                                                                plan.params.primary_spp, plan.params.emitter_edge_samples);
            } else if (plan.params.emitter_edge_samples > 0) {
                result = render_accumulation_buffer_with_edges(renderer, plan.width, plan.height, plan.whole_spp,
                                                               plan.params.primary_spp, plan.params.emitter_edge_samples);
            } else {
                result = render_accumulation_buffer(renderer, plan.width, plan.height, plan.whole_spp);
            }
            break;
        case Method::independent:
            result = render_independent(renderer, plan.width, plan.height, plan.whole_spp);
            break;
        case Method::adaptive:
            result = render_adaptive(renderer, plan.width, plan.height, plan.whole_spp, plan.params.thresholds);
            break;
        case Method::hierarchical:
            throw std::logic_error("run_baseline called for the hierarchical method");
    }
    Outcome outcome{std::move(result.image), result.shaded_samples, result.primary_samples, result.spp(), {},
                    ordered_json::object(), std::nullopt};
    outcome.details["light_samples"] = result.shaded_samples;
    outcome.details["primary_samples"] = result.primary_samples;
    if (plan.method == Method::adaptive) {
        outcome.report.push_back(fmt::format("refined pixels: {} of {}", result.refined_pixels,
                                             static_cast<int64_t>(plan.width) * plan.height));
        outcome.details["refined_pixels"] = result.refined_pixels;
    }
    return outcome;
}

// The Vulkan renderer's options. Shadow maps serve the shared-stream methods only: the
// per-pixel ones (independent, adaptive) ray-cast their shadows.
SceneRendererOptions scene_renderer_options(const RenderOptions& options, const RenderPlan& plan) {
    const bool shadow_maps = plan.method == Method::hierarchical || plan.method == Method::accum;
    if (options.shadow_resolution != 0 && !shadow_maps) {
        throw UsageError("--shadow-resolution: method '" + options.method +
                         "' casts shadow rays (each pixel its own samples); shadow maps serve hierarchical and accum");
    }
    if (!options.coarse_shadow_resolution.empty() && !shadow_maps) {
        throw UsageError("--coarse-shadow-resolution: method '" + options.method +
                         "' casts shadow rays (each pixel its own samples); shadow maps serve hierarchical and accum");
    }
    const int full =
        shadow_maps ? resolved_shadow_resolution(plan.scene->info, options.shadow_resolution, plan.width, plan.height)
                    : 0;
    const int coarse =
        shadow_maps ? resolved_coarse_shadow_resolution(plan.scene->info, options.coarse_shadow_resolution, full) : 0;
    return {options.device, splitting_option_value(options.splitting_option, options.splitting), full, coarse};
}

ExrAttributes render_attributes(const RenderOptions& options, const RenderPlan& plan, const Outcome& outcome) {
    ExrAttributes attributes = {
        {"scene", plan.scene->info.name},
        {"method", method_name(plan.method)},
        {"spp_requested", format_number(options.spp)},
        {"spp_shaded", format_number(outcome.spp_shaded)},
        {"sampler", std::string(to_string(plan.sampler))},
        {"seed", std::to_string(options.seed)},
    };
    // Only the parameters the method used, so that a file never claims a setting that did nothing.
    const HierarchicalParams& params = plan.params;
    if (plan.method == Method::hierarchical) {
        add_hierarchical_attributes(attributes, params);
        attributes.emplace_back("precision", options.precision);
    } else if (plan.method == Method::adaptive) {
        attributes.emplace_back("thresholds", format_thresholds(params.thresholds));
    } else if (plan.method == Method::accum && (params.demodulate || params.emitter_edge_samples > 0)) {
        if (params.demodulate) attributes.emplace_back("demodulate", "on");
        attributes.emplace_back("primary_spp", std::to_string(params.primary_spp));
        if (params.emitter_edge_samples > 0) {
            attributes.emplace_back("emitter_edge_samples", std::to_string(params.emitter_edge_samples));
        }
    }
    if (options.splitting != 1) attributes.emplace_back("splitting", std::to_string(options.splitting));
    const SceneRendererOptions renderer_options = scene_renderer_options(options, plan);
    if (const int shadow = renderer_options.shadow_resolution; shadow != 0) {
        attributes.emplace_back("shadow_resolution", std::to_string(shadow));
    }
    if (const int coarse = renderer_options.coarse_shadow_resolution; coarse != 0) {
        attributes.emplace_back("coarse_shadow_resolution", std::to_string(coarse));
    }
    if (!options.hierarchy.empty()) attributes.emplace_back("hierarchy", options.hierarchy);
    attributes.emplace_back("width", std::to_string(plan.width));
    attributes.emplace_back("height", std::to_string(plan.height));
    attributes.emplace_back("version", kHabVersion);
    return attributes;
}

// --dump and --flags-png show one pyramid: not with one hierarchy per light.
void check_one_pyramid(int hierarchies, const RenderOptions& options) {
    if (hierarchies > 0 && (!options.dump.empty() || !options.flags_png.empty())) {
        throw UsageError("--dump and --flags-png show one pyramid; with --hierarchy per-light there is one per light "
                         "(use --hierarchy single)");
    }
}

}  // namespace

CLI::App* add_render_command(CLI::App& app, RenderOptions& o) {
    CLI::App* command = app.add_subcommand("render", "Render a scene by the hierarchical method (ALGORITHM.md 5, 9, 10) or a baseline; with --master, its error against a master");
    command->add_option("--scene", o.scene, "Scene (see `hab scenes`)")->capture_default_str();
    command->add_option("--method", o.method, "hierarchical | accum | independent | adaptive")->capture_default_str();
    command->add_option("--spp", o.spp, "Average samples per pixel N (whole for the baselines)")->capture_default_str();
    add_hierarchical_options(command, o.hierarchical, " (hierarchical)");
    command->add_option("--sampler", o.sampler, "random | halton | sobol")->capture_default_str();
    command->add_option("--seed", o.seed, "Sampler seed")->check(no_minus_sign())->capture_default_str();
    o.width_option = command->add_option("--width", o.width, "Image width [default: the scene's]");
    o.height_option = command->add_option("--height", o.height, "Image height [default: the scene's]");
    command->add_option("--master", o.master, "Master EXR of the same size: print the RMSE against it");
    command->add_option("--precision", o.precision, "Golden model arithmetic: fp64 | fp32 (hierarchical)")
        ->capture_default_str();
    command->add_option("--out", o.out, "Output EXR (float32 RGB)")->capture_default_str();
    command->add_option("--device", o.device, "Vulkan scenes: device index N, or 'list' [default: a GPU if any, else lavapipe]");
    o.splitting_option =
        command->add_option("--splitting", o.splitting,
                            "Vulkan scenes: stratified light samples per sample (splitting) [default: 1, or the scene file's]");
    add_shadow_resolution_option(command, o.shadow_resolution, o.coarse_shadow_resolution);
    command->add_option("--hierarchy", o.hierarchy,
                        "per-light (one hierarchy per area light, images summed: ALGORITHM.md 7) | single "
                        "[default: per-light when the scene has more than one light]");
    command->add_option("--png", o.png, "Also write a tone-mapped sRGB PNG of the image");
    command->add_option("--exposure", o.exposure, "Exposure of the PNG: linear scale before clamping to [0, 1]")
        ->capture_default_str();
    command->add_option("--dump", o.dump, "Write the final pyramid as a per-level dump (multipart EXR; hierarchical)");
    command->add_option("--flags-png", o.flags_png,
                        "Write the localization map as a PNG (hierarchical; the paper's figure 5 colours)");
    command->add_option("--report", o.report,
                        "Write every figure printed, typed, with the resolved parameters, as JSON (docs/formats.md)");
    return command;
}

int run_render(const RenderOptions& options) {
    if (list_devices_if_asked(options.device)) return kExitSuccess;
    const RenderPlan plan = plan_render(options);
    const SceneInfo& info = plan.scene->info;
    const auto sampler = scene_sampler(plan.sampler, options.seed, info);
    const std::unique_ptr<Renderer> scene_renderer =
        make_scene_renderer(info, sampler, scene_renderer_options(options, plan));

    const uint64_t expected_samples =
        plan.method == Method::hierarchical
            ? expected_hierarchical_samples(*plan.lattice, plan.params)
            : static_cast<uint64_t>(plan.whole_spp) * static_cast<uint64_t>(plan.width) * static_cast<uint64_t>(plan.height);
    const int hierarchies = hierarchies_option(options.hierarchy, *scene_renderer);
    check_one_pyramid(hierarchies, options);

    const auto start = std::chrono::steady_clock::now();
    const Outcome outcome = [&] {
        if (hierarchies > 0) return run_per_light(*scene_renderer, hierarchies, plan, expected_samples);
        ProgressRenderer renderer(*scene_renderer, expected_samples, "hab render", progress_terminal());
        Outcome single = plan.method == Method::hierarchical ? run_hierarchical(renderer, plan) : run_baseline(renderer, plan);
        renderer.finish();
        return single;
    }();
    const std::chrono::duration<double> wall_time = std::chrono::steady_clock::now() - start;

    fmt::print("scene: {}\n", info.name);
    if (plan.lattice) {
        fmt::print("size: {}x{} (padded {}x{}, levels {})\n", plan.width, plan.height, plan.lattice->padded_width(),
                   plan.lattice->padded_height(), plan.lattice->levels());
    } else {
        fmt::print("size: {}x{}\n", plan.width, plan.height);
    }
    const HierarchicalParams& p = plan.params;
    if (plan.method == Method::hierarchical) {
        fmt::print("method: hierarchical ({}, alpha {}, nfail {}, thresholds {}, t1-scale {}, t2-scale {}, lmax {}, "
                   "propagate-localization {})\n",
                   options.precision, p.alpha, p.n_fail, format_thresholds(p.thresholds), p.t1_scale, p.t2_scale,
                   p.radiance_bound, p.propagate_localization ? "on" : "off");
        if (p.geometry_criterion) {
            fmt::print("geometry criterion: on (T_n {} degrees, T_z {}, N_g {}{})\n", format_number(p.normal_threshold),
                       format_number(p.depth_threshold), p.primary_spp, p.surface_predictor ? ", surface predictor" : "");
        }
        if (p.demodulate) fmt::print("demodulated: on (N_g {}, L_max on D)\n", p.primary_spp);
        if (p.emitter_edge_samples > 0) fmt::print("emitter-edge samples: {}\n", p.emitter_edge_samples);
    } else if (plan.method == Method::adaptive) {
        fmt::print("method: adaptive (thresholds {})\n", format_thresholds(plan.params.thresholds));
    } else if (plan.method == Method::accum && (p.demodulate || p.emitter_edge_samples > 0)) {
        fmt::print("method: accum ({}N_g {}{})\n", p.demodulate ? "demodulated, " : "", p.primary_spp,
                   p.emitter_edge_samples > 0 ? fmt::format(", emitter-edge samples {}", p.emitter_edge_samples) : "");
    } else {
        fmt::print("method: {}\n", method_name(plan.method));
    }
    fmt::print("sampler: {}, seed {}, {} dimensions\n", to_string(plan.sampler), options.seed, info.sample_dimensions);
    fmt::print("spp requested: {}\n", format_number(options.spp));
    fmt::print("spp shaded: {} ({} samples)\n", format_number(outcome.spp_shaded), outcome.shaded_samples);
    const double pixels = static_cast<double>(plan.width) * plan.height;
    if (outcome.primary_samples > 0) {
        fmt::print("primary spp: {} ({} primary samples)\n",
                   format_number(static_cast<double>(outcome.primary_samples) / pixels), outcome.primary_samples);
    }
    for (const std::string& line : outcome.report) fmt::print("{}\n", line);
    for (const std::string& line : renderer_report(*scene_renderer)) fmt::print("{}\n", line);
    fmt::print("wall time: {:.3g} s\n", wall_time.count());
    std::optional<MeasuredErrors> errors;
    if (plan.master) {
        errors = measure_errors(*scene_renderer, outcome.image, *plan.master);
        for (const std::string& line : error_lines(*errors)) fmt::print("{}\n", line);
    }

    write_exr(options.out, outcome.image, render_attributes(options, plan, outcome));
    fmt::print("wrote: {}\n", options.out);
    if (!options.png.empty()) {
        write_png_tonemapped(options.png, outcome.image, options.exposure);
        fmt::print("wrote: {}\n", options.png);
    }
    if (!options.dump.empty()) {
        PyramidSnapshot snapshot = snapshot_of(*outcome.reconstruction);
        snapshot.attributes = render_attributes(options, plan, outcome);
        write_level_dump(options.dump, snapshot);
        fmt::print("wrote: {}\n", options.dump);
    }
    if (!options.flags_png.empty()) {
        write_localization_png(options.flags_png, *outcome.reconstruction);
        fmt::print("wrote: {}\n", options.flags_png);
    }
    if (!options.report.empty()) {
        ordered_json report = {{"command", "render"},
                               {"version", kHabVersion},
                               {"scene", info.name},
                               {"width", plan.width},
                               {"height", plan.height},
                               {"method", method_name(plan.method)},
                               {"sampler", to_string(plan.sampler)},
                               {"seed", options.seed},
                               {"attributes", ordered_json::object()},
                               {"spp_requested", options.spp},
                               {"spp_shaded", outcome.spp_shaded},
                               {"light_samples", outcome.shaded_samples},
                               {"primary_spp", static_cast<double>(outcome.primary_samples) / pixels},
                               {"primary_samples", outcome.primary_samples},
                               {"wall_seconds", wall_time.count()}};
        for (const auto& [name, value] : render_attributes(options, plan, outcome)) report["attributes"][name] = value;
        if (plan.method == Method::hierarchical) report["parameters"] = parameters_json(plan.params);
        report["details"] = outcome.details;
        report["renderer"] = renderer_json(*scene_renderer);
        report["errors"] = errors ? errors_json(*errors) : ordered_json(nullptr);
        write_text_file(options.report, report.dump(2) + "\n");
        fmt::print("wrote: {}\n", options.report);
    }
    return kExitSuccess;
}

void check_render_options(const RenderOptions& options) {
    const RenderPlan plan = plan_render(options);
    const SceneInfo& info = plan.scene->info;
    scene_sampler(plan.sampler, options.seed, info);
    check_one_pyramid(check_scene_renderer_options(info, scene_renderer_options(options, plan), options.hierarchy),
                      options);
}

}  // namespace hab::cli

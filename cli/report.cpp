#include "cli/report.hpp"

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include "cli/commands.hpp"
#include "raster/vulkan_renderer.hpp"

namespace hab::cli {

void write_text_file(const std::string& path, const std::string& text) {
    const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        out << text;
        out.flush();
        if (!out) {
            std::error_code ignored;
            std::filesystem::remove(temporary, ignored);
            throw std::runtime_error("cannot write '" + path + "'");
        }
    }
    std::error_code error;
    std::filesystem::rename(temporary, path, error);
    if (error) {
        std::filesystem::remove(temporary, error);
        throw std::runtime_error("cannot rename the temporary file over '" + path + "'");
    }
}

std::string fnv1a_hex(const std::string& text) {
    uint64_t h = 0xcbf29ce484222325ULL;
    for (unsigned char c : text) {
        h ^= c;
        h *= 0x100000001b3ULL;
    }
    return fmt::format("{:016x}", h);
}

void add_hierarchical_attributes(ExrAttributes& a, const HierarchicalParams& p) {
    a.emplace_back("alpha", format_number(p.alpha));
    a.emplace_back("levels", std::to_string(p.levels));
    a.emplace_back("nfail", std::to_string(p.n_fail));
    a.emplace_back("thresholds", format_thresholds(p.thresholds));
    a.emplace_back("t1_scale", format_number(p.t1_scale));
    a.emplace_back("t2_scale", format_number(p.t2_scale));
    a.emplace_back("lmax", format_number(p.radiance_bound));
    a.emplace_back("propagate_localization", p.propagate_localization ? "on" : "off");
    if (p.geometry_criterion) {
        a.emplace_back("geometry_criterion", "on");
        a.emplace_back("tn", format_number(p.normal_threshold));
        a.emplace_back("tz", format_number(p.depth_threshold));
        if (p.surface_predictor) a.emplace_back("surface_predictor", "on");
    }
    if (p.demodulate) a.emplace_back("demodulate", "on");
    if (p.primary_passes()) a.emplace_back("primary_spp", std::to_string(p.primary_spp));
    if (p.power_of_two_levels) a.emplace_back("level_samples", "pow2");
    if (p.emitter_edge_samples > 0) a.emplace_back("emitter_edge_samples", std::to_string(p.emitter_edge_samples));
    if (p.shared_zeros) a.emplace_back("shared_zeros", "on");
}

ordered_json parameters_json(const HierarchicalParams& p) {
    ordered_json j = {{"spp", p.spp},
            {"alpha", p.alpha},
            {"levels", p.levels},
            {"n_fail", p.n_fail},
            {"thresholds", {p.thresholds[0], p.thresholds[1], p.thresholds[2]}},
            {"t1_scale", p.t1_scale},
            {"t2_scale", p.t2_scale},
            {"radiance_bound", p.radiance_bound},
            {"propagate_localization", p.propagate_localization},
            {"geometry_criterion", p.geometry_criterion},
            {"demodulate", p.demodulate},
            {"primary_spp", p.primary_passes() ? p.primary_spp : 0},
            {"normal_threshold", p.normal_threshold},
            {"depth_threshold", p.depth_threshold}};
    if (p.surface_predictor) j["surface_predictor"] = true;  // (absent when off, as before the extension)
    if (p.power_of_two_levels) j["level_samples"] = "pow2";  // (absent for §3's formula, likewise)
    if (p.emitter_edge_samples > 0) j["emitter_edge_samples"] = p.emitter_edge_samples;  // (absent when off)
    if (p.shared_zeros) j["shared_zeros"] = true;  // (absent when off)
    return j;
}

namespace {

ordered_json counts_json(const std::array<uint64_t, kPointFlagCount>& flags,
                         const std::array<uint64_t, kLocalizationReasons.size()>& reasons,
                         const std::array<uint64_t, kGeometryParts.size()>& parts) {
    ordered_json points = ordered_json::object(), why = ordered_json::object(), geometry = ordered_json::object();
    for (int f = 0; f < kPointFlagCount; ++f) points[to_string(static_cast<PointFlag>(f))] = flags[static_cast<size_t>(f)];
    for (size_t r = 0; r < kLocalizationReasons.size(); ++r) why[kLocalizationReasons[r].id] = reasons[r];
    for (size_t g = 0; g < kGeometryParts.size(); ++g) geometry[kGeometryParts[g].id] = parts[g];
    return {{"points", points}, {"reasons", why}, {"geometry_parts", geometry}};
}

std::array<uint64_t, kLocalizationReasons.size()> reason_counts(const Reconstruction& r) {
    std::array<uint64_t, kLocalizationReasons.size()> counts{};
    for (const uint8_t bits : r.reasons) {
        for (size_t b = 0; b < counts.size(); ++b) counts[b] += (bits & kLocalizationReasons[b].bit) != 0;
    }
    return counts;
}

}  // namespace

ordered_json reconstruction_json(const Reconstruction& r) {
    ordered_json out = {{"n_per_level", r.n_per_level},
                        {"padded_points", r.lattice.padded_pixels()},
                        {"light_samples", r.shaded_samples},
                        {"failsafe_extra_samples", r.failsafe_extra_samples},
                        {"primary_samples", r.primary_samples}};
    out.update(counts_json(r.flag_counts(), reason_counts(r), r.geometry_parts));
    if (r.surface_predictor) out["surface_predicted_points"] = r.surface_predicted;
    if (r.emitter_edge_pixels > 0) out["emitter_edge_pixels"] = r.emitter_edge_pixels;
    if (r.shared_zeros) out["zeros_exempted_points"] = r.zeros_exempted;
    return out;
}

ordered_json summed_counts_json(const std::vector<Reconstruction>& per_light) {
    std::array<uint64_t, kPointFlagCount> flags{};
    std::array<uint64_t, kLocalizationReasons.size()> reasons{};
    std::array<uint64_t, kGeometryParts.size()> parts{};
    for (const Reconstruction& r : per_light) {
        const auto f = r.flag_counts();
        const auto why = reason_counts(r);
        for (size_t k = 0; k < f.size(); ++k) flags[k] += f[k];
        for (size_t k = 0; k < why.size(); ++k) reasons[k] += why[k];
        for (size_t k = 0; k < parts.size(); ++k) parts[k] += r.geometry_parts[k];
    }
    ordered_json out = counts_json(flags, reasons, parts);
    if (!per_light.empty() && per_light.front().surface_predictor) {
        uint64_t predicted = 0;
        for (const Reconstruction& r : per_light) predicted += r.surface_predicted;
        out["surface_predicted_points"] = predicted;
    }
    uint64_t edge_pixels = 0;  // each light's hierarchy finds and samples its own emitters' edges
    for (const Reconstruction& r : per_light) edge_pixels += r.emitter_edge_pixels;
    if (edge_pixels > 0) out["emitter_edge_pixels"] = edge_pixels;
    if (!per_light.empty() && per_light.front().shared_zeros) {
        uint64_t exempted = 0;
        for (const Reconstruction& r : per_light) exempted += r.zeros_exempted;
        out["zeros_exempted_points"] = exempted;
    }
    return out;
}

std::vector<std::string> reconstruction_lines(const Reconstruction& r) {
    std::vector<std::string> lines;
    std::string n_per_level;
    for (uint32_t n : r.n_per_level) n_per_level += fmt::format(" {}", n);
    lines.push_back(fmt::format("N_l (levels 0..{}):{}", r.lattice.levels(), n_per_level));
    lines.push_back(fmt::format("failsafe extra samples: {}", r.failsafe_extra_samples));
    const auto counts = r.flag_counts();
    const double padded = static_cast<double>(r.lattice.padded_pixels());
    std::string shares;
    for (int flag = 0; flag < kPointFlagCount; ++flag) {
        const uint64_t count = counts[static_cast<size_t>(flag)];
        shares += fmt::format("{}{} {:.2f}% ({})", flag == 0 ? "" : ", ", to_string(static_cast<PointFlag>(flag)),
                              100.0 * static_cast<double>(count) / padded, count);
    }
    lines.push_back(fmt::format("points ({} padded): {}", r.lattice.padded_pixels(), shares));
    const auto reasons = reason_counts(r);
    std::string text;
    for (size_t b = 0; b < reasons.size(); ++b) {
        text += fmt::format("{}{} {}", b == 0 ? "" : ", ", kLocalizationReasons[b].label, reasons[b]);
    }
    lines.push_back("localization reasons (points): " + text);
    if (!r.z_pyramid.levels.empty()) {
        std::string parts;
        for (size_t g = 0; g < kGeometryParts.size(); ++g) {
            parts += fmt::format("{}{} {}", g == 0 ? "" : ", ", kGeometryParts[g].label, r.geometry_parts[g]);
        }
        lines.push_back("geometry criterion parts (points): " + parts);
    }
    if (r.surface_predictor) {
        lines.push_back(fmt::format("surface predictor: {} points criterion 4 fired on predicted from their own surface",
                                    r.surface_predicted));
    }
    if (r.shared_zeros) {
        lines.push_back(fmt::format("shared zeros: criterion 3 set aside on {} points", r.zeros_exempted));
    }
    return lines;
}

namespace {

// {"256": cubes, "64": cubes, ...}: the shadow cubes rendered per face resolution (texels a side).
ordered_json shadow_cubes_per_resolution(const VulkanRenderStats& s) {
    ordered_json out = ordered_json::object();
    for (auto it = s.shadow_passes_per_resolution.rbegin(); it != s.shadow_passes_per_resolution.rend(); ++it) {
        out[std::to_string(it->first)] = it->second;
    }
    return out;
}

}  // namespace

ordered_json renderer_json(const Renderer& renderer) {
    const auto* vulkan = dynamic_cast<const VulkanRenderer*>(&renderer);
    if (vulkan == nullptr) return nullptr;
    const VulkanRenderStats& s = vulkan->stats();
    const VulkanDeviceInfo& d = vulkan->context().device_info();
    return {{"device", d.name},
            {"device_type", d.type},
            {"device_index", d.index},
            {"passes", s.passes},
            {"primary_passes", s.primary_passes},
            {"shadow_cubes", s.shadow_passes},
            {"shadow_cubes_per_light", s.shadow_passes_per_light},
            {"submissions", s.submissions},
            {"shadow_resolution", vulkan->shadow_resolution()},
            {"shadow_cubes_per_resolution", shadow_cubes_per_resolution(s)},
            {"shadow_atlas_bytes", s.shadow_atlas_bytes},
            {"max_target_image_bytes", s.max_target_image_bytes},
            {"nonfinite_samples", s.nonfinite_samples}};
}

MeasuredErrors measure_errors(Renderer& renderer, const Image& image, const Image& master) {
    const std::vector<uint8_t> emitters = emitter_pixels(renderer, image.width, image.height);
    return {error_measures(image, master, emitters), flip_error(image, master)};
}

std::vector<std::string> error_lines(const MeasuredErrors& e) {
    const ErrorMeasures& m = e.measures;
    return {fmt::format("RMSE vs MASTER: {}", format_number(m.rmse)),
            fmt::format("display RMSE vs MASTER: {}", format_number(m.display_rmse)),
            fmt::format("relMSE vs MASTER: {}", format_number(m.relmse)),
            e.flip.mean ? fmt::format("FLIP vs MASTER: {}", format_number(*e.flip.mean))
                        : "FLIP vs MASTER: unavailable (" + e.flip.problem + ")",
            fmt::format("RMSE without emitter pixels vs MASTER: {} ({} emitter pixels left out)",
                        format_number(m.rmse_without_emitters), m.emitter_pixels)};
}

ordered_json errors_json(const MeasuredErrors& e) {
    const ErrorMeasures& m = e.measures;
    return {{"rmse", m.rmse},
            {"display_rmse", m.display_rmse},
            {"relmse", m.relmse},
            {"flip", e.flip.mean ? ordered_json(*e.flip.mean) : ordered_json(nullptr)},
            {"flip_problem", e.flip.problem},
            {"rmse_without_emitters", m.rmse_without_emitters},
            {"emitter_pixels", m.emitter_pixels}};
}

}  // namespace hab::cli

#include <cmath>
#include <cstdlib>
#include <limits>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"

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

const AnalyticSceneEntry& scene_option(const std::string& name) {
    try {
        return find_analytic_scene(name);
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

// `hab inspect DUMP.exr`: a per-level summary of a level dump, and one level as a PNG.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/display_views.hpp"
#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"
#include "cli/png_io.hpp"

namespace hab::cli {
namespace {

// Point (a, b) of Λ_l is new at level l unless both a and b are even (l >= 1).
bool is_new_point(const LevelSnapshot& level, size_t index) {
    if (level.level == 0) return true;
    const size_t a = index % static_cast<size_t>(level.width), b = index / static_cast<size_t>(level.width);
    return a % 2 == 1 || b % 2 == 1;
}

constexpr const char* kChannelNames = "L, E, min, max, corrector, D, zmin, zmax, id, cone";

// The values of a channel as an image of the level's points: the RGB groups as they are, the
// Z pyramid's scalars (ALGORITHM.md §9) as grey scaled to the largest finite value (infinite
// depths, and ids below 0, black).
std::vector<Rgb> channel_values(const LevelSnapshot& level, const std::string& name) {
    if (name == "L") return level.reconstructed;
    if (name == "E") return level.estimate;
    if (name == "min") return level.min;
    if (name == "max") return level.max;
    if (name == "corrector") return level.corrector;
    const std::vector<float>* scalars = name == "zmin" ? &level.z_min
                                        : name == "zmax" ? &level.z_max
                                        : name == "id"   ? &level.z_id
                                        : name == "cone" ? &level.z_cone
                                                         : nullptr;
    if (name == "D" || scalars != nullptr) {
        if (level.reconstructed.empty()) return {};  // the name check alone
        if (name == "D") {
            if (level.reflected.empty()) throw UsageError("--channel D: the dump holds no D (a run without --demodulate)");
            return level.reflected;
        }
        if (scalars->empty()) {
            throw UsageError("--channel " + name + ": the dump holds no Z pyramid (a run without --geometry-criterion)");
        }
        float most = 0.0f;
        for (float v : *scalars) {
            if (std::isfinite(v)) most = std::max(most, v);
        }
        std::vector<Rgb> grey(scalars->size());
        for (size_t i = 0; i < grey.size(); ++i) {
            const float v = (*scalars)[i];
            grey[i] = Rgb::splat(std::isfinite(v) && v > 0.0f && most > 0.0f ? v / most : 0.0f);
        }
        return grey;
    }
    throw UsageError("--channel: unknown channel '" + name + "' (known: " + kChannelNames + ")");
}

int run_inspect_view(const InspectOptions& options) {
    if (options.png.empty()) throw UsageError("--view: give --png to write the view");
    ViewMode mode = view_option(options.view, options.master);
    if (mode == ViewMode::level && options.level_option->count() == 0) throw UsageError("--view level: needs --level");
    check_out_option(options.png, "--png");
    const PyramidSnapshot snapshot = read_level_dump(options.file);
    const auto [width, height] = dump_image_size(snapshot);
    std::optional<Image> master;
    if (!options.master.empty()) master = read_exr(options.master);
    Image image;
    try {
        image = view_image(snapshot, width, height, mode, options.level, master);
    } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--view ") + options.view + ": " + error.what());
    }
    if (mode == ViewMode::scanout || mode == ViewMode::level) {
        write_png_tonemapped(options.png, image, options.exposure);
    } else {
        write_png_display(options.png, image);  // false colours, shown as they are
    }
    fmt::print("wrote: {} ({} view, {}x{})\n", options.png, to_string(mode), width, height);
    return kExitSuccess;
}

}  // namespace

CLI::App* add_inspect_command(CLI::App& app, InspectOptions& o) {
    CLI::App* command = app.add_subcommand("inspect", "Summarize a per-level dump, or export one level as PNG");
    command->add_option("file", o.file, "Level dump (multipart EXR written by --dump)")->required();
    o.level_option = command->add_option("--level", o.level, "The level to export with --png");
    command->add_option("--png", o.png, "Write that level as a tone-mapped PNG (one pixel per point)");
    command->add_option("--channel", o.channel,
                        "L | E | min | max | corrector | D (demodulated) | zmin | zmax | id | cone (the Z pyramid: "
                        "depth range, object, normal cone angle)")
        ->capture_default_str();
    command->add_option("--exposure", o.exposure, "Exposure of the PNG")->capture_default_str();
    command->add_option("--view", o.view,
                        "With --png: a display view of the W x H image instead: scanout | level (with --level) | "
                        "flags | samples | error (with --master) | geometry (the Z pyramid each pixel's criterion 4 read)");
    command->add_option("--master", o.master, "Master EXR for the error view");
    return command;
}

int run_inspect(const InspectOptions& options) {
    (void)channel_values(LevelSnapshot{}, options.channel);  // an unknown --channel is an error even without --png
    if (!options.view.empty()) return run_inspect_view(options);
    if (!options.png.empty() && options.level_option->count() == 0) throw UsageError("--png: name the level with --level");
    if (options.level_option->count() > 0 && options.png.empty()) throw UsageError("--level: give --png to export it");
    if (!std::isfinite(options.exposure) || options.exposure <= 0.0) {
        throw UsageError(fmt::format("--exposure: must be a positive number, got {}", options.exposure));
    }
    const PyramidSnapshot snapshot = read_level_dump(options.file);
    if (!options.png.empty()) {
        if (options.level < 0 || options.level >= static_cast<int>(snapshot.levels.size())) {
            throw UsageError(fmt::format("--level: {} is not a level of '{}' (levels 0 to {})", options.level, options.file,
                                         snapshot.levels.size() - 1));
        }
        const LevelSnapshot& level = snapshot.levels[static_cast<size_t>(options.level)];
        const std::vector<Rgb> values = channel_values(level, options.channel);
        check_out_option(options.png, "--png");
        Image image(level.width, level.height);
        image.pixels = values;
        write_png_tonemapped(options.png, image, options.exposure);
        fmt::print("wrote: {} (level {}, {} channel, {}x{})\n", options.png, level.level, options.channel, level.width,
                   level.height);
        return kExitSuccess;
    }

    fmt::print("dump: {} (padded {}x{}, {} levels, after pass {})\n", options.file, snapshot.padded_width,
               snapshot.padded_height, snapshot.levels.size(), snapshot.pass < 0 ? std::string("end") : std::to_string(snapshot.pass));
    for (const auto& [key, value] : snapshot.attributes) fmt::print("{}: {}\n", key, value);
    for (const LevelSnapshot& level : snapshot.levels) {
        std::array<uint64_t, kPointFlagCount> flags{};
        uint64_t new_points = 0, samples = 0;
        double corrector_sum = 0;
        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
        for (size_t i = 0; i < level.reconstructed.size(); ++i) {
            for (int c = 0; c < kChannels; ++c) {
                lo = std::min(lo, level.reconstructed[i][c]);
                hi = std::max(hi, level.reconstructed[i][c]);
            }
            if (!is_new_point(level, i)) continue;
            ++new_points;
            ++flags[static_cast<size_t>(level.flags[i])];
            samples += level.samples[i];
            for (int c = 0; c < kChannels; ++c) corrector_sum += std::abs(level.corrector[i][c]);
        }
        std::string flag_text;
        for (int f = 0; f < kPointFlagCount; ++f) {
            if (flags[static_cast<size_t>(f)] == 0) continue;
            flag_text += fmt::format("{}{} {}", flag_text.empty() ? "" : ", ", to_string(static_cast<PointFlag>(f)),
                                     flags[static_cast<size_t>(f)]);
        }
        std::string z_text;
        if (level.has_z() && level.level >= 1) {  // the Z pyramid of the level's new points
            uint64_t mixed = 0, background = 0;
            float widest = 0.0f;
            for (size_t i = 0; i < level.z_id.size(); ++i) {
                if (!is_new_point(level, i)) continue;
                mixed += level.z_id[i] == static_cast<float>(kMixedObject) ? 1 : 0;
                background += level.z_id[i] == static_cast<float>(kNoObject) ? 1 : 0;
                widest = std::max(widest, level.z_cone[i]);
            }
            z_text = fmt::format("; Z: {} supports of several objects, {} of nothing, widest normal cone {:.3g} degrees",
                                 mixed, background, widest);
        }
        fmt::print("level {}: {}x{} points (stride {}), {} new; N_l {}; samples {}; {}; mean |corrector| {:.6g}; "
                   "value range [{:.6g}, {:.6g}]{}{}\n",
                   level.level, level.width, level.height, level.stride, new_points, level.n, samples, flag_text,
                   new_points ? corrector_sum / (3.0 * static_cast<double>(new_points)) : 0.0, lo, hi,
                   level.reflected.empty() ? "" : "; demodulated (D)", z_text);
    }
    return kExitSuccess;
}

}  // namespace hab::cli

// `hab compare`: what the hierarchy buys. The hierarchical method and the other methods named,
// each a `hab render` subprocess with its --report (every figure comes from those reports, so
// the table equals separate render runs), at the same light-sample budget and the accumulation
// buffer also at the hierarchy's wall time; then the accumulation buffer's samples per pixel at
// equal error (a ladder of accum runs, interpolated log-log) and the work saved per error
// measure; optionally a PNG sheet (tools/compare_sheet.py, matplotlib) and a JSON report.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "cli/png_io.hpp"
#include "cli/report.hpp"
#include "cli/subprocess.hpp"

namespace hab::cli {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kMethods = {"hierarchical", "accum", "independent", "adaptive"};
// The error measures of ALGORITHM.md §11 that the table and the work saved use.
const std::vector<std::string> kMeasures = {"rmse", "display_rmse", "relmse", "flip"};

// A scratch directory removed with everything in it when the command ends (--keep moves the
// images elsewhere instead).
struct ScratchDirectory {
    fs::path path;
    ScratchDirectory() {
        std::string pattern = (fs::temp_directory_path() / "hab-compare-XXXXXX").string();
        if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot make a scratch directory in " +
                                                                           fs::temp_directory_path().string());
        path = pattern;
    }
    ~ScratchDirectory() {
        std::error_code ignored;
        fs::remove_all(path, ignored);
    }
    ScratchDirectory(const ScratchDirectory&) = delete;
    ScratchDirectory& operator=(const ScratchDirectory&) = delete;
};

std::vector<std::string> parse_methods(const std::string& text) {
    std::vector<std::string> methods;
    size_t begin = 0;
    while (begin <= text.size()) {
        const size_t end = std::min(text.find(',', begin), text.size());
        const std::string name = text.substr(begin, end - begin);
        if (std::find(kMethods.begin(), kMethods.end(), name) == kMethods.end()) {
            throw UsageError("--methods: unknown method '" + name + "' (known: hierarchical, accum, independent, adaptive)");
        }
        if (std::find(methods.begin(), methods.end(), name) != methods.end()) {
            throw UsageError("--methods: '" + name + "' named twice");
        }
        methods.push_back(name);
        begin = end + 1;
    }
    return methods;
}

// One `hab render` run and what its report says.
struct Row {
    std::string label;
    std::string method;
    double spp_requested = 0.0;
    std::vector<std::string> extra;  // further render options (emitter-edge samples)
    nlohmann::json report;
    fs::path image;
    fs::path flags;          // hierarchical: the localization map
    nlohmann::json sim;      // --sim: the `hab sim` report of the same run (null: none)
};

double number(const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }

class Comparison {
public:
    Comparison(const CompareOptions& options, fs::path scratch) : options_(options), scratch_(std::move(scratch)) {}

    Row run(const std::string& label, const std::string& method, double spp, std::vector<std::string> extra = {}) {
        const std::string stem = fmt::format("{}-{}", runs_++, method);
        Row row{label, method, spp, std::move(extra), {}, scratch_ / (stem + ".exr"), {}, {}};
        const fs::path report_path = scratch_ / (stem + ".report.json");
        std::vector<std::string> args = {"render", "--scene", options_.scene, "--method", method, "--spp",
                                         format_number(spp), "--master", fs::absolute(options_.master).string(),
                                         "--sampler", options_.sampler,
                                         "--seed", std::to_string(options_.seed), "--out", row.image.string(),
                                         "--report", report_path.string()};
        if (options_.width > 0) args.insert(args.end(), {"--width", std::to_string(options_.width)});
        if (options_.height > 0) args.insert(args.end(), {"--height", std::to_string(options_.height)});
        if (!options_.device.empty()) args.insert(args.end(), {"--device", options_.device});
        args.insert(args.end(), row.extra.begin(), row.extra.end());
        if (method == "hierarchical" && scene_lights(scene_option(options_.scene).info) <= 1) {
            row.flags = scratch_ / (stem + ".flags.png");  // one pyramid to show (per-light runs have several)
            args.insert(args.end(), {"--flags-png", row.flags.string()});
        }
        const Subprocess result = run_program(self_executable(), args, scratch_);
        if (result.exit_code != 0) {
            throw std::runtime_error(fmt::format("hab render --method {} --spp {} failed: {}", method, format_number(spp),
                                                 result.err));
        }
        row.report = nlohmann::json::parse(read_file(report_path));
        return row;
    }

    // The controller's cycles for a row: `hab sim` with the row's parameters (the accumulation
    // buffer is the same controller with m = 0, criterion 4 and demodulation off, as accum
    // runs); independent and adaptive have no controller model.
    void simulate(Row& row) {
        if (row.method != "hierarchical" && row.method != "accum") return;
        if (!row.extra.empty()) return;  // the accumulation buffer's controller takes no emitter-edge pass
        const std::string stem = fmt::format("{}-sim-{}", runs_++, row.method);
        const fs::path report_path = scratch_ / (stem + ".report.json");
        std::vector<std::string> args = {"sim", "--scene", options_.scene, "--spp", format_number(row.spp_requested),
                                         "--master", fs::absolute(options_.master).string(), "--sampler",
                                         options_.sampler, "--seed", std::to_string(options_.seed), "--out",
                                         (scratch_ / (stem + ".exr")).string(), "--report", report_path.string()};
        if (row.method == "accum") args.insert(args.end(), {"--levels", "0", "--no-geometry-criterion", "--no-demodulate"});
        if (options_.width > 0) args.insert(args.end(), {"--width", std::to_string(options_.width)});
        if (options_.height > 0) args.insert(args.end(), {"--height", std::to_string(options_.height)});
        if (!options_.device.empty()) args.insert(args.end(), {"--device", options_.device});
        const Subprocess result = run_program(self_executable(), args, scratch_);
        if (result.exit_code != 0) {
            throw std::runtime_error(fmt::format("hab sim ({} at {} spp) failed: {}", row.method,
                                                 format_number(row.spp_requested), result.err));
        }
        row.sim = nlohmann::json::parse(read_file(report_path));
    }

private:
    const CompareOptions& options_;
    fs::path scratch_;
    int runs_ = 0;
};

// The accumulation buffer's spp at which `measure` equals `target`, interpolated log-log between
// the two ladder runs around it; nullopt when the ladder never got there.
std::optional<double> spp_at_equal_error(const std::vector<Row>& ladder, const std::string& measure, double target) {
    if (!std::isfinite(target) || target <= 0.0) return std::nullopt;
    for (size_t k = 0; k + 1 < ladder.size(); ++k) {
        const double s0 = number(ladder[k].report.at("spp_shaded")), s1 = number(ladder[k + 1].report.at("spp_shaded"));
        const double e0 = number(ladder[k].report.at("errors").at(measure));
        const double e1 = number(ladder[k + 1].report.at("errors").at(measure));
        if (!(e0 > 0.0) || !(e1 > 0.0)) continue;
        if (e0 >= target && target >= e1) {
            if (e0 == e1) return s0;
            const double f = std::log(target / e0) / std::log(e1 / e0);
            return std::exp(std::log(s0) + f * (std::log(s1) - std::log(s0)));
        }
    }
    if (!ladder.empty() && number(ladder.front().report.at("errors").at(measure)) <= target) {
        return number(ladder.front().report.at("spp_shaded"));  // accum at 1 spp is already as good
    }
    return std::nullopt;
}

std::string cell(double v, const char* format = "{:.4g}") {
    return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("-");
}

ordered_json row_json(const Row& row) {
    const nlohmann::json& r = row.report;
    ordered_json j = {{"label", row.label},
                      {"method", row.method},
                      {"spp_requested", row.spp_requested},
                      {"spp_shaded", r.at("spp_shaded")},
                      {"primary_spp", r.at("primary_spp")},
                      {"wall_seconds", r.at("wall_seconds")},
                      {"errors", r.at("errors")}};
    if (!row.sim.is_null()) {
        j["controller"] = {{"cycles", row.sim.at("cycles")},
                           {"cycles_reconstruction", row.sim.at("cycles_reconstruction")},
                           {"spp_shaded", row.sim.at("spp_shaded")},
                           {"configuration_hash", row.sim.at("configuration_hash")},
                           {"errors", row.sim.at("errors")}};
    }
    return j;
}

}  // namespace

CLI::App* add_compare_command(CLI::App& app, CompareOptions& o) {
    CLI::App* command = app.add_subcommand(
        "compare", "What the hierarchy buys: it and other methods at the same light samples (accum also at its wall "
                   "time), every error measure against a master, the work saved at equal error, a PNG sheet");
    command->add_option("--scene", o.scene, "Scene (see `hab scenes`)")->capture_default_str();
    command->add_option("--spp", o.spp, "The hierarchical method's samples per pixel N")->capture_default_str();
    command->add_option("--methods", o.methods,
                        "Comma-separated: hierarchical, accum, independent, adaptive (the others run at the "
                        "hierarchy's light spp, rounded)")
        ->capture_default_str();
    command->add_option("--master", o.master, "Master EXR of the same size (hab master)")->required();
    command->add_option("--sampler", o.sampler, "random | halton | sobol")->capture_default_str();
    command->add_option("--seed", o.seed, "Sampler seed")->check(no_minus_sign())->capture_default_str();
    command->add_option("--width", o.width, "Image width [default: the scene's]");
    command->add_option("--height", o.height, "Image height [default: the scene's]");
    command->add_option("--device", o.device, "Vulkan scenes: device index N [default: a GPU if any, else lavapipe]");
    command->add_option("--sheet", o.sheet,
                        "Write a PNG sheet: each image, the localization map, and each method's error map on one "
                        "colour scale (tools/compare_sheet.py)");
    command->add_option("--report", o.report, "Write every figure, typed, as JSON (docs/formats.md)");
    command->add_option("--keep", o.keep, "Keep each run's image, report and localization map in this directory");
    command->add_flag("--sim", o.sim,
                      "Also run the controller's cycle-level model (hab sim) on the hierarchical and accum rows and "
                      "show its cycles");
    return command;
}

int run_compare(const CompareOptions& options) {
    // Everything checked before anything runs.
    const std::vector<std::string> methods = parse_methods(options.methods);
    check_spp(options.spp);
    const SceneInfo& info = scene_option(options.scene).info;
    sampler_option(options.sampler);
    if (options.width < 0 || options.height < 0) throw UsageError("--width, --height: must be >= 1");
    const int width = options.width > 0 ? options.width : info.default_width;
    const int height = options.height > 0 ? options.height : info.default_height;
    master_option(options.master, width, height);  // readable, and the size of the image
    if (!options.sheet.empty()) check_out_option(options.sheet, "--sheet");
    if (!options.report.empty()) check_out_option(options.report, "--report");
    if (!options.keep.empty()) {
        std::error_code error;
        fs::create_directories(options.keep, error);
        if (error || !fs::is_directory(options.keep)) throw UsageError("--keep: cannot make directory '" + options.keep + "'");
    }

    ScratchDirectory scratch;
    const fs::path images = options.keep.empty() ? scratch.path : fs::absolute(options.keep);
    Comparison comparison(options, images);
    std::vector<Row> rows;
    const bool hierarchical = std::find(methods.begin(), methods.end(), "hierarchical") != methods.end();
    double budget = options.spp;  // the others' spp: the hierarchy's light spp, rounded
    double hierarchy_wall = 0.0;
    if (hierarchical) {
        rows.push_back(comparison.run("hierarchical", "hierarchical", options.spp));
        budget = std::max(1.0, std::round(number(rows.back().report.at("spp_shaded"))));
        hierarchy_wall = number(rows.back().report.at("wall_seconds"));
    } else {
        budget = std::max(1.0, std::round(options.spp));
    }
    for (const std::string& method : methods) {
        if (method == "hierarchical") continue;
        rows.push_back(comparison.run(fmt::format("{} (same light spp)", method), method, budget));
        if (method == "accum" && hierarchical) {
            const double per_spp = number(rows.back().report.at("wall_seconds")) / budget;
            const double at_time = std::max(1.0, std::floor(hierarchy_wall / std::max(per_spp, 1e-9)));
            rows.push_back(comparison.run("accum (same wall time)", "accum", at_time));
            // The hierarchy's emitter-edge samples (on by default) help the accumulation buffer
            // too: the same samples at the same light spp, so that the hierarchy's own gain shows.
            const nlohmann::json& h = rows.front().report;
            const uint64_t edge_pixels = h.at("details").value("emitter_edge_pixels", uint64_t{0});
            const uint64_t n_e = h.at("parameters").value("emitter_edge_samples", uint64_t{0});
            if (edge_pixels > 0 && n_e > 0) {
                rows.push_back(comparison.run("accum + emitter edges", "accum", budget,
                                              {"--emitter-edge-samples", std::to_string(n_e)}));
            }
        }
    }

    // The accumulation buffer's spp at the hierarchy's error: a ladder 1, 2, 4, ... until every
    // measure is at or below the hierarchy's (at most 64 times its light spp).
    std::vector<Row> ladder;
    ordered_json saved = ordered_json::object();
    if (hierarchical) {
        const nlohmann::json& target = rows.front().report.at("errors");
        const double light_spp = number(rows.front().report.at("spp_shaded"));
        for (double spp = 1.0; spp <= std::max(64.0 * light_spp, 2.0); spp *= 2.0) {
            ladder.push_back(comparison.run(fmt::format("accum ladder {}", format_number(spp)), "accum", spp));
            bool all_reached = true;
            for (const std::string& m : kMeasures) {
                const double e = number(ladder.back().report.at("errors").at(m)), t = number(target.at(m));
                all_reached = all_reached && (!std::isfinite(t) || (std::isfinite(e) && e <= t));
            }
            if (all_reached) break;
        }
        for (const std::string& m : kMeasures) {
            const std::optional<double> accum_spp = spp_at_equal_error(ladder, m, number(target.at(m)));
            saved[m] = accum_spp ? ordered_json{{"accum_spp", *accum_spp}, {"saved", *accum_spp / light_spp}}
                                 : ordered_json(nullptr);
        }
    }

    if (options.sim) {
        for (Row& row : rows) comparison.simulate(row);
    }

    fmt::print("scene: {}, {}x{}, master {}\n", info.name, width, height, options.master);
    const std::string cycles_heading = options.sim ? fmt::format(" {:>11}", "cycles") : "";
    fmt::print("{:<28} {:>9} {:>9} {:>8}{} {:>9} {:>9} {:>9} {:>9}\n", "method", "light spp", "prim spp", "wall s",
               cycles_heading, "RMSE", "disp RMSE", "relMSE", "FLIP");
    for (const Row& row : rows) {
        const nlohmann::json& r = row.report;
        const nlohmann::json& e = r.at("errors");
        const std::string cycles =
            !options.sim ? "" : fmt::format(" {:>11}", row.sim.is_null() ? std::string("-") : cell(number(row.sim.at("cycles")), "{:.0f}"));
        fmt::print("{:<28} {:>9} {:>9} {:>8}{} {:>9} {:>9} {:>9} {:>9}\n", row.label, cell(number(r.at("spp_shaded"))),
                   cell(number(r.at("primary_spp"))), cell(number(r.at("wall_seconds")), "{:.3g}"), cycles,
                   cell(number(e.at("rmse"))), cell(number(e.at("display_rmse"))), cell(number(e.at("relmse"))),
                   cell(number(e.at("flip"))));
    }
    if (options.sim) {
        fmt::print("cycles: hab sim of the same run, frame with its final scan-out (accum: the same controller with "
                   "m = 0); its images are the golden model's in fp32\n");
    }
    if (hierarchical) {
        std::string line = "work saved at equal error (accum's spp there / the hierarchy's light spp):";
        for (const std::string& m : kMeasures) {
            const ordered_json& s = saved[m];
            line += s.is_null() ? fmt::format(" {} beyond the ladder,", m)
                                : fmt::format(" {} {:.2f}x ({:.3g} spp),", m, s["saved"].get<double>(),
                                              s["accum_spp"].get<double>());
        }
        line.pop_back();
        fmt::print("{}\n", line);
    }

    ordered_json report = {{"command", "compare"}, {"version", kHabVersion}, {"scene", info.name},
                           {"width", width},       {"height", height},      {"master", options.master},
                           {"spp", options.spp},   {"sampler", options.sampler}, {"seed", options.seed}};
    report["rows"] = ordered_json::array();
    for (const Row& row : rows) {
        ordered_json j = row_json(row);
        j["image"] = row.image.string();
        if (!row.flags.empty()) j["localization_map"] = row.flags.string();
        report["rows"].push_back(j);
    }
    report["localization_legend"] = ordered_json::array();  // the map's colours (cli/png_io.cpp)
    const auto legend = [&](const std::string& label, const Rgb& c) {
        report["localization_legend"].push_back({{"label", label}, {"rgb", {c[0], c[1], c[2]}}});
    };
    for (const PointFlag flag : {PointFlag::base, PointFlag::hierarchical, PointFlag::local, PointFlag::failsafe,
                                 PointFlag::interpolated}) {
        legend(to_string(flag), localization_colour(flag));
    }
    legend("localized by geometry (criterion 4)", localization_colour(PointFlag::local, reason_geometry));
    legend("predicted from its own surface (criterion 4 fired)", localization_colour(PointFlag::hierarchical, kSurfacePredictedMark));
    report["accum_ladder"] = ordered_json::array();
    for (const Row& row : ladder) report["accum_ladder"].push_back(row_json(row));
    report["work_saved"] = saved;

    if (!options.sheet.empty()) {
        const fs::path sheet_report = scratch.path / "sheet-input.json";
        write_text_file(sheet_report.string(), report.dump(2) + "\n");
        const Subprocess sheet = run_program(project_python(),
                                             {project_tool("compare_sheet.py"), sheet_report.string(), "--out",
                                              options.sheet},
                                             scratch.path);
        if (sheet.exit_code != 0) throw std::runtime_error("the sheet (tools/compare_sheet.py) failed: " + sheet.err);
        const nlohmann::json written = nlohmann::json::parse(sheet.out);
        report["sheet"] = {{"path", options.sheet}, {"width", written.at("width")}, {"height", written.at("height")}};
        fmt::print("wrote: {} ({}x{})\n", options.sheet, written.at("width").get<int>(), written.at("height").get<int>());
    }
    if (!options.keep.empty()) fmt::print("kept: {}\n", options.keep);
    if (options.keep.empty()) {  // the images went with the scratch directory
        for (ordered_json& row : report["rows"]) {
            row.erase("image");
            row.erase("localization_map");
        }
    }
    if (!options.report.empty()) {
        write_text_file(options.report, report.dump(2) + "\n");
        fmt::print("wrote: {}\n", options.report);
    }
    return kExitSuccess;
}

}  // namespace hab::cli

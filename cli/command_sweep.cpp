// `hab sweep`: methods x spp x seeds x parameters from a sweep file, each run a `hab render`
// subprocess against a cached master; results as JSON and CSV, one row per run with the exact
// command that reproduces it. Resumable, shardable, mergeable (docs/formats.md).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/subprocess.hpp"
#include "cli/exr_io.hpp"
#include "cli/sweep.hpp"

extern char** environ;

namespace hab::cli {
namespace {

namespace fs = std::filesystem;
using ordered_json = nlohmann::ordered_json;

// The sweep's own copy of this hab binary, in its scratch directory (copy_self_executable):
// every run of a sweep is the binary that started it, even when a build replaces
// build/hab while the sweep runs.
fs::path sweep_executable(const fs::path& scratch) { return scratch / "hab"; }

// Copies the running binary there, and returns its contents' hash, read once: a progress
// file's rows are reused only by the same binary (a rebuild in between would mix two binaries'
// rows in one result).
std::string copy_self_executable(const fs::path& scratch) {
    // /proc/self/exe reads the running binary's own file even when its path now names another.
    const fs::path copy = sweep_executable(scratch);
    std::ifstream in("/proc/self/exe", std::ios::binary);
    std::ofstream out(copy, std::ios::binary);
    // FNV-1a over 8-byte words (a 100 MB binary with its debug information in well under a
    // second, sanitizer builds included), the length last.
    uint64_t h = 0xcbf29ce484222325ULL, length = 0;
    std::vector<uint64_t> buffer(size_t{1} << 17);
    while (in && out) {
        in.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(buffer.size() * 8));
        const auto got = static_cast<size_t>(in.gcount());
        out.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(got));
        if (got % 8 != 0) std::memset(reinterpret_cast<char*>(buffer.data()) + got, 0, 8 - got % 8);
        for (size_t k = 0; k < (got + 7) / 8; ++k) {
            h ^= buffer[k];
            h *= 0x100000001b3ULL;
        }
        length += got;
    }
    out.close();
    if (!in.eof() || !out) throw std::runtime_error("cannot copy hab's binary to " + copy.string());
    fs::permissions(copy, fs::perms::owner_all, fs::perm_options::replace);
    h ^= length;
    h *= 0x100000001b3ULL;
    return fmt::format("{:016x}", h);
}

// The rows an interrupted run of this sweep by this binary finished, by index (none without
// a progress file).
std::map<size_t, ordered_json> read_progress(const std::string& progress_path, const std::string& sweep_hash,
                                             const std::string& binary) {
    std::map<size_t, ordered_json> done;
    if (!fs::exists(progress_path)) return done;
    std::ifstream in(progress_path);
    for (std::string line; std::getline(in, line);) {
        ordered_json row;
        try {
            row = ordered_json::parse(line);
        } catch (const std::exception&) {
            continue;  // a line cut short by the interruption
        }
        if (row.value("sweep", "") != sweep_hash) {
            throw std::runtime_error("progress file '" + progress_path + "' belongs to another sweep: remove it");
        }
        if (row.value("hab_binary", "") != binary) {
            throw std::runtime_error("progress file '" + progress_path + "' was written by another hab binary (" +
                                     row.value("hab_binary", std::string("unknown")) + ", this one " + binary +
                                     "): remove it to rerun the sweep, or resume with that binary");
        }
        row.erase("sweep");
        row.erase("hab_binary");
        done[row.at("index").get<size_t>()] = row;
    }
    return done;
}

// Runs the sweep's copy of this hab binary with `args`; an interrupted child interrupts the
// sweep the same way.
Subprocess run_hab(const std::vector<std::string>& args, const fs::path& scratch) {
    return run_program(sweep_executable(scratch).string(), args, scratch);
}

std::string shell_quoted(const std::string& word) {
    if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./,:=") ==
                             std::string::npos) {
        return word;
    }
    std::string q = "'";
    for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string command_line(const std::vector<std::string>& args) {
    std::string text = shell_quoted(self_executable());
    for (const std::string& a : args) text += " " + shell_quoted(a);
    return text;
}

// A "controller" run is `hab sim` (the hierarchical method through the cycle-level model):
// the method is not one of sim's options.
bool is_controller(const SweepRun& run) { return run.value("--method") == "controller"; }

std::vector<std::string> render_args(const SweepRun& run) {
    std::vector<std::string> args{is_controller(run) ? "sim" : "render"};
    for (const auto& [option, value] : run.options) {
        if (option == "--method" && is_controller(run)) continue;
        args.push_back(option);
        if (!value.empty()) args.push_back(value);
    }
    return args;
}

// "key: value" lines of hab's report (docs/formats.md).
// The `hab master` command of half h (0 or 1) of a master.
std::vector<std::string> master_args(const std::string& scene, int width, int height, const MasterSpec& spec, int h,
                                     const std::string& out) {
    return {"master", "--scene", scene, "--width", std::to_string(width), "--height", std::to_string(height),
            "--sampler", spec.sampler, "--seed", std::to_string(spec.seed + static_cast<uint64_t>(h)), "--spp",
            std::to_string(spec.spp / 2), "--out", out};
}

// The master of one scene and size: two independent halves averaged; their difference
// estimates the master's own RMSE (half the RMSE between the halves).
struct Master {
    std::string path;
    double error_estimate = 0;
};

// hab's masters are named by the scene's content too (scene_content_key): a scene file, mesh or
// texture edited in place gets a new master. Mitsuba's render Mitsuba's own Cornell box.
Master ensure_master(const fs::path& cache, const std::string& scene, int width, int height, const MasterSpec& spec,
                     const fs::path& scratch) {
    std::string scene_file_name = scene;  // a scene file's path names one file of the cache
    for (char& c : scene_file_name) {
        if (c == '/' || c == '\\') c = '_';
    }
    const bool mitsuba = spec.renderer == "mitsuba";
    const fs::path path =
        fs::absolute(cache) / (mitsuba ? fmt::format("master-mitsuba-{}-{}x{}-seed{}-{}spp.exr", scene_file_name, width,
                                                     height, spec.seed, spec.spp)
                                       : fmt::format("master-{}-{}x{}-{}-seed{}-{}spp-{}.exr", scene_file_name, width,
                                                     height, spec.sampler, spec.seed, spec.spp,
                                                     scene_content_key(scene_option(scene).info, 0)));
    if (fs::exists(path)) {
        for (const auto& [key, value] : read_exr_attributes(path.string())) {
            if (key == "error_estimate") return Master{path.string(), std::stod(value)};
        }
        throw std::runtime_error("cached master '" + path.string() + "' has no hab.error_estimate: remove it");
    }
    Image halves[2];
    for (int h = 0; h < 2; ++h) {
        const fs::path half = scratch / fmt::format("half{}.exr", h);
        const Subprocess run =
            mitsuba ? run_program(project_python(),
                                  {project_tool("mitsuba_master.py"), "--width", std::to_string(width), "--height",
                                   std::to_string(height), "--spp", std::to_string(spec.spp / 2), "--seed",
                                   std::to_string(spec.seed + static_cast<uint64_t>(h)), "--out", half.string()},
                                  scratch)
                    : run_hab(master_args(scene, width, height, spec, h, half.string()), scratch);
        if (run.exit_code != 0) throw std::runtime_error("making the master failed: " + run.err);
        halves[h] = read_exr(half.string());
        fs::remove(half);
    }
    Image master(width, height);
    for (size_t i = 0; i < master.pixels.size(); ++i) {
        for (int c = 0; c < kChannels; ++c) {
            master.pixels[i][c] = 0.5f * (halves[0].pixels[i][c] + halves[1].pixels[i][c]);
        }
    }
    const double error = 0.5 * rmse(halves[0], halves[1]);
    write_exr(path.string(), master,
              {{"scene", scene},
               {"method", mitsuba ? "mitsuba master" : "master"},
               {"spp_requested", std::to_string(spec.spp)},
               {"sampler", spec.sampler},
               {"seed", fmt::format("{} and {}", spec.seed, spec.seed + 1)},
               {"width", std::to_string(width)},
               {"height", std::to_string(height)},
               {"error_estimate", format_number(error)},
               {"version", kHabVersion}});
    return Master{path.string(), error};
}

// Parses `args` (a subcommand and its options, as run_hab would run them) with the command's
// own CLI11 definition, as main() does, and runs the command's checks on the options, without
// running the command.
template <class Options>
void check_command(const std::vector<std::string>& args, CLI::App* (*add)(CLI::App&, Options&),
                   void (*check)(const Options&)) {
    CLI::App app{"hab"};
    app.require_subcommand(1);
    app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    Options options;
    add(app, options);
    std::vector<const char*> argv{"hab"};
    for (const std::string& a : args) argv.push_back(a.c_str());
    try {
        app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::ParseError& error) {
        throw UsageError(error.what());
    }
    check(options);
}

// "method=accum, spp=-2": a run's grid values.
std::string describe(const SweepRun& run) {
    std::string text;
    for (const auto& [option, value] : run.options) {
        text += fmt::format("{}{}={}", text.empty() ? "" : ", ", option.substr(2), value.empty() ? "true" : value);
    }
    return text;
}

// A sweep works in <temp>/hab-sweep-<pid> and removes it at the end; one stopped by a signal
// (Ctrl-C) cannot, so each sweep first removes those of sweeps no longer running (the process
// <pid> is gone). A directory whose pid is alive, or not ours to remove, is left alone.
void remove_stale_scratch(const fs::path& temp) {
    std::error_code ec;
    for (const fs::directory_entry& entry : fs::directory_iterator(temp, ec)) {
        const std::string name = entry.path().filename().string();
        if (!name.starts_with("hab-sweep-") || !entry.is_directory(ec)) continue;
        const std::string digits = name.substr(10);
        if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
        const auto pid = static_cast<pid_t>(std::stol(digits));
        if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
        fs::remove_all(entry.path(), ec);
    }
}

// The scene and size of a run's master: the run's, else the scene's defaults.
struct MasterKey {
    std::string scene;
    int width = 0, height = 0;
    std::string text() const { return fmt::format("{}/{}x{}", scene, width, height); }
};
MasterKey master_key(const SweepRun& run) {
    MasterKey key;
    key.scene = run.value("--scene").empty() ? RenderOptions{}.scene : run.value("--scene");
    const SceneInfo& info = scene_option(key.scene).info;
    key.width = run.value("--width").empty() ? info.default_width : std::stoi(run.value("--width"));
    key.height = run.value("--height").empty() ? info.default_height : std::stoi(run.value("--height"));
    return key;
}

// Every run of the grid (every shard's) and every master it needs, checked as the command that
// will run it checks its options, before anything is rendered or written: a bad value is a
// UsageError naming the sweep file, the run and its values, and the problem.
void check_plan(const SweepPlan& plan) {
    const fs::path probe_dir = fs::temp_directory_path();  // stands in for the runs' scratch directory
    const std::string out = (probe_dir / fmt::format("hab-sweep-check-{}.exr", ::getpid())).string();
    std::set<std::string> masters;
    for (const SweepRun& run : plan.runs) {
        std::string where = fmt::format("sweep file '{}': run {} ({})", plan.file, run.index, describe(run));
        try {
            std::vector<std::string> args = render_args(run);
            if (is_controller(run)) {
                args.insert(args.end(), {"--out", out, "--stats", out + ".stats.json"});
                check_command<SimOptions>(args, add_sim_command, check_sim_options);
            } else {
                args.insert(args.end(), {"--out", out});  // --master: made once the grid is checked
                check_command<RenderOptions>(args, add_render_command, check_render_options);
            }
            const MasterKey key = master_key(run);
            if (masters.insert(key.text()).second) {
                where = fmt::format("sweep file '{}': the master of run {} (scene {}, {}x{}, master spp={}, sampler={}, "
                                    "seed={})",
                                    plan.file, run.index, key.scene, key.width, key.height, plan.master.spp,
                                    plan.master.sampler, plan.master.seed);
                if (plan.master.renderer == "mitsuba" && key.scene != "cornell") {
                    throw UsageError("master.renderer mitsuba renders the built-in Cornell box only, not scene '" +
                                     key.scene + "'");
                }
                check_command<MasterOptions>(master_args(key.scene, key.width, key.height, plan.master, 0, out),
                                             add_master_command, check_master_options);
            }
        } catch (const UsageError& error) {
            throw UsageError(where + ": " + error.what());
        } catch (const std::exception& error) {
            throw std::runtime_error(where + ": " + error.what());
        }
    }
}

// A value as JSON: a number when the text is one, else the text.
ordered_json typed(const std::string& text) {
    if (text.empty()) return true;  // a flag given without a value
    try {
        size_t used = 0;
        const double v = std::stod(text, &used);
        if (used == text.size()) {
            if (v == std::floor(v) && std::abs(v) < 9.0e15) return static_cast<int64_t>(v);
            return v;
        }
    } catch (const std::exception&) {
    }
    return text;
}

ordered_json run_row(const SweepRun& run, const Master& master, const fs::path& scratch, const fs::path& images) {
    std::vector<std::string> args = render_args(run);
    const std::string image_name = fmt::format("run-{}.exr", run.index);
    const fs::path image = (images.empty() ? scratch : images) / image_name;
    const bool controller = is_controller(run);
    const std::string report_name = fmt::format("run-{}.report.json", run.index);
    const fs::path report_path = (images.empty() ? scratch : images) / report_name;
    args.insert(args.end(), {"--master", master.path, "--out", image.string(), "--report", report_path.string()});
    const Subprocess result = run_hab(args, scratch);
    if (result.exit_code != 0) {
        throw std::runtime_error(fmt::format("run {} failed ({}): {}", run.index, command_line(args), result.err));
    }
    // Every figure comes from the run's own --report (docs/formats.md, "Reports").
    const nlohmann::json report = nlohmann::json::parse(read_file(report_path));
    if (images.empty()) {
        fs::remove(image);
        fs::remove(report_path);
    }
    ordered_json row;
    row["index"] = run.index;
    for (const auto& [option, value] : run.options) {
        if (option.starts_with("--no-")) {
            row[option.substr(5)] = false;  // a switch given off
        } else {
            row[option.substr(2)] = typed(value);
        }
    }
    row["spp_shaded"] = report.at("spp_shaded").get<double>();
    row["primary_spp"] = report.at("primary_spp").get<double>();
    const nlohmann::json& errors = report.at("errors");
    for (const char* measure : {"rmse", "display_rmse", "relmse", "flip", "rmse_without_emitters"}) row[measure] = errors.at(measure);
    row["master_rmse_estimate"] = master.error_estimate;
    row["wall_time_s"] = report.at("wall_seconds").get<double>();
    const nlohmann::json& details = report.at("details");
    if (details.contains("points")) {  // the hierarchical method: the shares of the padded points
        double points = 0;
        for (const auto& [flag, count] : details.at("points").items()) points += count.get<double>();
        for (const auto& [flag, count] : details.at("points").items()) {
            row["share_" + flag] = points > 0 ? count.get<double>() / points : 0.0;
        }
        for (const auto& [reason, count] : details.at("reasons").items()) row["localized_" + reason] = count;
    }
    if (controller) {
        // The simulated hardware's cost (docs/controller.md): cycles and what the renderer did.
        const nlohmann::json& s = report.at("stats");
        row["cycles"] = s.at("cycles.total").get<uint64_t>();
        row["cycles_reconstruction"] = s.at("cycles.reconstruction").get<uint64_t>();
        row["passes"] = s.at("renderer.passes").get<uint64_t>();
        row["failsafe_passes"] = s.at("renderer.failsafe_passes").get<uint64_t>();
        row["geometry_submissions"] = s.at("renderer.geometry_submissions").get<uint64_t>();
        row["memory_bytes"] = s.at("memory.read_bytes").get<uint64_t>() + s.at("memory.write_bytes").get<uint64_t>();
        row["word_format"] = report.at("attributes").at("word_format");
    }
    if (images.empty()) {  // the image was not kept: write it where you like
        args[args.size() - 3] = image_name;
        args.back() = report_name;
    }
    row["command"] = command_line(args);
    return row;
}

void write_text_atomically(const std::string& path, const std::string& text) {
    const std::string temporary = temporary_path_for(path);
    {
        std::ofstream out(temporary);
        out << text;
        if (!out.flush()) {
            fs::remove(temporary);
            throw std::runtime_error("cannot write '" + path + "'");
        }
    }
    fs::rename(temporary, path);
}

void write_results(const std::string& json_path, const ordered_json& doc) {
    write_text_atomically(json_path, doc.dump(2) + "\n");
    const fs::path csv = fs::path(json_path).replace_extension(".csv");
    write_text_atomically(csv.string(), rows_to_csv(doc.at("rows")));
}

}  // namespace

CLI::App* add_sweep_command(CLI::App& app, SweepOptions& o) {
    CLI::App* command = app.add_subcommand("sweep", "Run a grid of renders from a sweep file against cached masters");
    command->add_option("file", o.file, "Sweep file (JSON; see docs/formats.md)");
    command->add_option("--out", o.out, "Results (JSON; the CSV goes beside it)")->capture_default_str();
    command->add_option("--cache", o.cache, "Directory of cached masters")->capture_default_str();
    command->add_option("--shard", o.shard, "Run only shard i of n (i/n), for batch systems")->capture_default_str();
    command->add_option("--keep-images", o.images, "Keep every run's EXR in this directory");
    command->add_option("--merge", o.merge, "Join the results files of all shards into --out")->expected(1, -1);
    return command;
}

int run_sweep(const SweepOptions& options) {
    if (!options.merge.empty()) {
        if (!options.file.empty()) throw UsageError("--merge joins results files: give no sweep file with it");
        check_out_option(options.out);
        const ordered_json merged = merge_results(options.merge);
        write_results(options.out, merged);
        fmt::print("merged: {} runs from {} files\nwrote: {}\n", merged.at("rows").size(), options.merge.size(), options.out);
        return kExitSuccess;
    }
    if (options.file.empty()) throw UsageError("name a sweep file (or --merge results files)");
    if (fs::path(options.out).extension() != ".json") throw UsageError("--out: the results file must end in .json");
    const SweepPlan plan = read_sweep_plan(options.file);
    const Shard shard = parse_shard(options.shard);
    check_plan(plan);  // before any master is rendered or any file written
    check_out_option(options.out);
    std::error_code ec;
    fs::create_directories(options.cache, ec);
    if (ec) throw std::runtime_error("--cache '" + options.cache + "': " + ec.message());
    if (!options.images.empty()) {
        fs::create_directories(options.images, ec);
        if (ec) throw std::runtime_error("--keep-images '" + options.images + "': " + ec.message());
    }

    // Finished rows survive an interruption in the progress file, one JSON line each.
    const std::string progress_path = options.out + ".progress.jsonl";
    remove_stale_scratch(fs::temp_directory_path());
    const fs::path scratch = fs::temp_directory_path() / fmt::format("hab-sweep-{}", ::getpid());
    fs::create_directories(scratch);
    std::string binary;
    std::map<size_t, ordered_json> done;
    try {
        binary = copy_self_executable(scratch);
        done = read_progress(progress_path, plan.hash, binary);
    } catch (...) {
        fs::remove_all(scratch, ec);
        throw;
    }
    std::ofstream progress(progress_path, std::ios::app);
    std::map<std::string, Master> masters;
    std::vector<ordered_json> rows;
    size_t ran = 0, reused = 0, total = 0;
    const auto start = std::chrono::steady_clock::now();
    try {
        for (const SweepRun& run : plan.runs) {
            if (run.index % shard.count != shard.index) continue;
            ++total;
            if (auto it = done.find(run.index); it != done.end()) {
                rows.push_back(it->second);
                ++reused;
                continue;
            }
            const MasterKey key = master_key(run);
            if (!masters.count(key.text())) {
                masters[key.text()] = ensure_master(options.cache, key.scene, key.width, key.height, plan.master, scratch);
            }
            ordered_json row = run_row(run, masters[key.text()], scratch, options.images);
            ordered_json line = row;
            line["sweep"] = plan.hash;
            line["hab_binary"] = binary;
            progress << line.dump() << "\n" << std::flush;
            rows.push_back(std::move(row));
            ++ran;
            fmt::print("run {} of {}: {} spp shaded, RMSE {}\n", ran + reused, total,
                       format_number(rows.back().at("spp_shaded").get<double>()),
                       format_number(rows.back().at("rmse").get<double>()));
            std::fflush(stdout);
        }
    } catch (...) {
        fs::remove_all(scratch, ec);
        throw;
    }
    fs::remove_all(scratch, ec);
    progress.close();
    write_results(options.out, results_document(plan, shard, std::move(rows)));
    fs::remove(progress_path, ec);
    const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - start;
    fmt::print("sweep {}: {} runs ({} ran, {} from an earlier interrupted sweep) in {:.3g} s\nwrote: {}\n", plan.hash,
               total, ran, reused, wall.count(), options.out);
    return kExitSuccess;
}

}  // namespace hab::cli

#pragma once
// The subcommands of `hab`: their options, how they are registered with CLI11, how they run,
// and the checks they share. Every check runs before anything is rendered.
//
// Exit codes: 0 success; 1 a runtime failure (a file that cannot be read or written, an
// error from the model while rendering); 2 a usage error (a bad option value, an unknown name).
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "hw_model/color.hpp"
#include "hw_model/sampler.hpp"
#include "raster/analytic_scenes.hpp"

namespace hab::cli {

// Mirrors project(hab VERSION …) in CMakeLists.txt; tests/test_cli.cpp checks that they agree.
inline constexpr const char* kHabVersion = "0.1.0";

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// A bad argument: reported as "hab <command>: error: <what>" with exit code 2. Anything else
// thrown by a command is a runtime failure (exit code 1).
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct RenderOptions {
    std::string scene = "softshadow";
    std::string method = "hierarchical";
    double spp = 4.0;
    double alpha = 0.3;
    int levels = 4;
    int n_fail = 0;  // only read when n_fail_option was given; else max(1, round(spp))
    std::string thresholds = "0.4,0.3,0.6";
    double t1_scale = 0.8;
    double t2_scale = 2.0;
    bool propagate_localization = false;
    double lmax = 0.0;  // only read when given; else the scene's radiance bound
    std::string sampler = "sobol";
    uint64_t seed = 1;
    int width = 0;  // only read when given; else the scene's default
    int height = 0;
    std::string master;  // empty: no RMSE
    std::string precision = "fp64";
    std::string out = "hab-render.exr";
    std::string png;        // empty: no tone-mapped PNG
    std::string flags_png;  // empty: no localization map (hierarchical only)
    std::string dump;       // empty: no per-level dump (hierarchical only)
    double exposure = 1.0;

    CLI::Option* n_fail_option = nullptr;
    CLI::Option* lmax_option = nullptr;
    CLI::Option* width_option = nullptr;
    CLI::Option* height_option = nullptr;
};

struct MasterOptions {
    std::string scene = "softshadow";
    double spp = 2500.0;
    std::string sampler = "sobol";
    uint64_t seed = 1000003;  // not render's default, so a master never shares its samples
    int width = 0;
    int height = 0;
    std::string out = "hab-master.exr";

    CLI::Option* width_option = nullptr;
    CLI::Option* height_option = nullptr;
};

struct SweepOptions {
    std::string file;
    std::string out = "sweep-results.json";
    std::string cache = "hab-masters";
    std::string shard = "0/1";
    std::string images;               // empty: run images are not kept
    std::vector<std::string> merge;  // results files to join instead of running
};

CLI::App* add_render_command(CLI::App& app, RenderOptions& options);
struct InspectOptions {
    std::string file;
    int level = 0;
    std::string png;
    std::string channel = "L";
    double exposure = 1.0;
    std::string view;    // a display view (scanout, level, flags, samples, error) instead of a level
    std::string master;  // for the error view
    CLI::Option* level_option = nullptr;
};

CLI::App* add_sweep_command(CLI::App& app, SweepOptions& options);
CLI::App* add_inspect_command(CLI::App& app, InspectOptions& options);
int run_inspect(const InspectOptions& options);
int run_sweep(const SweepOptions& options);
CLI::App* add_master_command(CLI::App& app, MasterOptions& options);
CLI::App* add_scenes_command(CLI::App& app);

int run_render(const RenderOptions& options);
int run_master(const MasterOptions& options);
int run_scenes();

// --- Checks and helpers shared by the commands (command_common.cpp) -----------------------

// spp must be a finite positive number no larger than a sample index can count.
void check_spp(double spp);
// The baselines and masters take whole samples per pixel: spp must be an integer.
uint32_t whole_spp(double spp, const std::string& what_needs_it);
const AnalyticSceneEntry& scene_option(const std::string& name);
SamplerKind sampler_option(const std::string& name);
// The value of --width / --height when given (it must be >= 1), else the scene's default.
int extent_option(const char* option_name, const CLI::Option* option, int value, int scene_default);
// "r,g,b": three comma-separated non-negative numbers, "inf" allowed.
RgbT<double> parse_thresholds(const std::string& text);
// The scene's sampler, with the scene's sample dimensions.
std::shared_ptr<const Sampler> scene_sampler(SamplerKind kind, uint64_t seed, const SceneInfo& scene);
// For unsigned options: CLI11 alone reads "-1" as 2^64 - 1.
CLI::Validator no_minus_sign();
// check_output_path, its message prefixed with "--out".
void check_out_option(const std::string& path, const char* option_name = "--out");

std::string format_number(double value);  // shortest text that reads back to the same double
std::string format_thresholds(const RgbT<double>& thresholds);

}  // namespace hab::cli

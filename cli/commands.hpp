#pragma once
// The subcommands of `hab`: their options, how they are registered with CLI11, how they run,
// and the checks they share. Every check runs before anything is rendered.
//
// Exit codes: 0 success; 1 a runtime failure (a file that cannot be read or written, an
// error from the model while rendering); 2 a usage error (a bad option value, an unknown name).
#include <array>
#include <cstdint>
#include <stdexcept>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/display_views.hpp"
#include "hw_model/color.hpp"
#include "hw_model/controller/config.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/sampler.hpp"
#include "raster/analytic_scenes.hpp"

namespace hab::cli {

// Mirrors project(hab VERSION …) in CMakeLists.txt; tests/test_cli.cpp checks that they agree.
inline constexpr const char* kHabVersion = "0.1.0";
// The commit `hab` was built from (short hash, "-dirty" when the checkout had changes, or
// "unknown"): generated at build time, linked into the hab executable only, and named by
// `hab --version` alone, so images and statistics stay byte-identical across commits.
extern const char* const kHabCommit;

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// A bad argument: reported as "hab <command>: error: <what>" with exit code 2. Anything else
// thrown by a command is a runtime failure (exit code 1).
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The hierarchical method's defaults in `render` and `sim`: the geometry criterion, the
// surface predictor and demodulated shading on, N_fail = kDefaultNfail (the study in docs/results.md, "The geometry
// criterion and demodulated shading", picked them; α stays the paper's 0.3, which the study
// found as good as 0.6 and 1); --paper gives the paper's method (ALGORITHM.md §5 exactly:
// both off, N_fail = N). The accumulation buffer is never demodulated unless --demodulate is
// given.
inline constexpr const char* kDefaultNfail = "4x";
inline constexpr const char* kPaperNfail = "1x";

// N_g when --primary-spp is not given: 16 with the surface predictor (its risk rule trusts a
// coverage of 1/N_g, and demodulation's albedo is a mean of N_g samples: docs/results.md,
// "Samples per level as nets", measured N_g = 16 never worse than 4 or 8 and up to 1.5x better
// on a texture), else 4 (the geometry study's figure, from before the surface predictor).
inline constexpr int kDefaultPrimarySpp = 16;
inline constexpr int kDefaultPrimarySppWithoutSurface = 4;

// N_e when --emitter-edge-samples is not given and the hierarchy demodulates (levels > 0, not
// --paper) on a scene with primary passes: 256 (docs/results.md, "Emitter edges by default":
// better display RMSE and FLIP than without on every Cornell box row measured, for 1-6% of the
// wall time); else off. The accumulation buffer takes them only when given.
inline constexpr int kDefaultEmitterEdgeSamples = 256;

// The hierarchical method's options, as `render` and `sim` both take them
// (add_hierarchical_options, read by hierarchical_params_option).
struct HierarchicalOptions {
    double alpha = 0.3;
    int levels = 4;
    std::string n_fail;  // a count, or "Cx" for C times N; empty: the default (--paper: N)
    std::string thresholds = "0.4,0.3,0.6";
    double t1_scale = 0.8;
    double t2_scale = 2.0;
    bool propagate_localization = false;
    double lmax = 0.0;  // only read when given; else the scene's bound (on D when demodulating)
    CLI::Option* lmax_option = nullptr;
    // ALGORITHM.md §9-§10: each given on (--geometry-criterion), given off (--no-…) or not
    // given (on for the hierarchical method unless --paper; off for the accumulation buffer).
    bool paper = false;
    bool geometry_on = false, geometry_off = false;
    bool surface_on = false, surface_off = false;
    bool shared_zeros_on = false, shared_zeros_off = false;
    bool demodulate_on = false, demodulate_off = false;
    std::string level_samples;  // N_l: "formula" (§3) or "pow2" (each floored to a power of two); empty: pow2, formula with --paper or m = 0
    std::string primary_spp;  // N_g: a count, or "Cx" for C times N; empty: kDefaultPrimarySpp, or kDefaultPrimarySppWithoutSurface
    double normal_threshold = 25.0;  // T_n, degrees
    double depth_threshold = 0.02;   // T_z
    std::string emitter_edge_samples;  // N_e: "off", a count, or "Cx" for C times N; empty: the default (above)
};

struct RenderOptions {
    std::string scene = "cornell";
    std::string method = "hierarchical";
    double spp = 4.0;
    HierarchicalOptions hierarchical;
    std::string sampler = "sobol";
    uint64_t seed = 1;
    int width = 0;  // only read when given; else the scene's default
    int height = 0;
    std::string master;  // empty: no RMSE
    std::string precision = "fp64";
    std::string out = "hab-render.exr";
    std::string device;  // Vulkan scenes: empty chooses, "list" lists the devices, N picks device N
    int splitting = 1;   // Vulkan scenes: light samples per primary sample (stratified)
    CLI::Option* splitting_option = nullptr;  // given? (else the scene's own splitting)
    int shadow_resolution = 0;  // Vulkan scenes: 0 (not given) is the renderer's default
    std::string coarse_shadow_resolution;  // Vulkan scenes: "off", a count; empty: the default
    std::string hierarchy;  // "per-light" | "single"; empty: per-light when the scene has several lights
    std::string png;        // empty: no tone-mapped PNG
    std::string flags_png;  // empty: no localization map (hierarchical only)
    std::string dump;       // empty: no per-level dump (hierarchical only)
    std::string report;     // empty: no JSON report
    double exposure = 1.0;

    CLI::Option* width_option = nullptr;
    CLI::Option* height_option = nullptr;
};

struct MasterOptions {
    std::string scene = "cornell";
    double spp = 2500.0;
    std::string sampler = "sobol";
    uint64_t seed = 1000003;  // not render's default, so a master never shares its samples
    int width = 0;
    int height = 0;
    std::string out = "hab-master.exr";
    std::string png;  // empty: no tone-mapped PNG
    std::string device;  // as RenderOptions::device
    int splitting = 1;   // as RenderOptions::splitting
    CLI::Option* splitting_option = nullptr;
    std::string hierarchy;  // as RenderOptions::hierarchy: one master per light, summed
    std::string cache;      // a directory of masters keyed by content (master_cache_path); empty: none

    CLI::Option* width_option = nullptr;
    CLI::Option* height_option = nullptr;
};

// `hab compare` (cli/command_compare.cpp): the hierarchy against the other methods.
struct CompareOptions {
    std::string scene = "cornell";
    double spp = 4.0;
    std::string methods = "hierarchical,accum";
    std::string master;
    std::string sampler = "sobol";
    uint64_t seed = 1;
    int width = 0;  // 0: the scene's
    int height = 0;
    std::string device;
    std::string sheet;   // PNG; empty: none
    std::string report;  // JSON; empty: none
    std::string keep;    // directory for each run's image and report; empty: a scratch directory
    bool sim = false;    // also `hab sim` the hierarchical and accum rows: controller cycles
};
CLI::App* add_compare_command(CLI::App& app, CompareOptions& options);
int run_compare(const CompareOptions& options);

struct SweepOptions {
    std::string file;
    std::string out = "sweep-results.json";
    std::string cache = "hab-masters";
    std::string shard = "0/1";
    std::string images;               // empty: run images are not kept
    std::vector<std::string> merge;  // results files to join instead of running
};

// `hab sim` (cli/command_sim.cpp): the controller's cycle-level model.
struct SimOptions {
    std::string scene = "cornell";
    std::string hw;     // empty: the built-in hardware defaults
    std::string stats;  // empty: no statistics file
    std::string schedule = "sample-major";
    double spp = 4.0;
    HierarchicalOptions hierarchical;
    std::string sampler = "sobol";
    uint64_t seed = 1;
    int width = 0;
    int height = 0;
    std::string device;
    int shadow_resolution = 0;  // as RenderOptions::shadow_resolution
    std::string coarse_shadow_resolution;  // as RenderOptions::coarse_shadow_resolution
    std::string out = "hab-sim.exr";
    std::string png;        // empty: no tone-mapped PNG of the final image
    std::string flags_png;  // empty: no localization map
    std::string trace;         // VCD of unit states and link occupancy; empty: none
    std::string chrome_trace;  // Chrome trace JSON (Perfetto); empty: none
    std::string trace_window = "0:100000";
    std::string dump;        // per-level dump (multipart EXR, docs/formats.md); empty: none
    std::string dump_after;  // "pass:K" | "level:L"; empty: the end of the frame
    bool view = false;        // show the progressive scan-out in a window while it runs
    bool view_close = false;  // close the window when the frame is done (else it stays)
    int view_scale = 0;       // screen pixels per image pixel; 0: the largest that fits
    bool view_hide_overlay = false;  // start with the window's overlay hidden
    std::string master;       // empty: no error measures
    std::string report;       // empty: no JSON report

    CLI::Option* width_option = nullptr;
    CLI::Option* height_option = nullptr;
};
CLI::App* add_sim_command(CLI::App& app, SimOptions& options);
int run_sim(const SimOptions& options);

// `hab config [--hw FILE] [--hash | --markdown]`: the controller's resolved configuration as
// JSON (the defaults without --hw: hw_model/controller/default_config.json is this output),
// its hash, or the parameter table docs/controller.md holds.
struct ConfigOptions {
    std::string hw;
    bool hash = false;
    bool markdown = false;
};
CLI::App* add_config_command(CLI::App& app, ConfigOptions& options);
// The configuration file of --hw, read as `sim` and `config` read it: a bad key or value is a
// usage error, a file that cannot be read a runtime failure, each naming --hw and the file.
ctl::ControllerConfig hardware_option(const std::string& path);
int run_config(const ConfigOptions& options);

CLI::App* add_render_command(CLI::App& app, RenderOptions& options);
struct ViewOptions {
    std::string file;
    std::string master;
    std::string view = "scanout";
    int level = 0;
    int scale = 0;  // 0: the largest whole scale that fits 1024x768
    double exposure = 1.0;
    uint64_t frames = 0;
    std::string device;
    bool hide_overlay = false;
};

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
CLI::App* add_view_command(CLI::App& app, ViewOptions& options);
int run_view(const ViewOptions& options);
int run_sweep(const SweepOptions& options);
CLI::App* add_master_command(CLI::App& app, MasterOptions& options);
CLI::App* add_scenes_command(CLI::App& app, std::vector<std::string>& files);

int run_render(const RenderOptions& options);
int run_master(const MasterOptions& options);
// Every check `hab render`, `hab sim` and `hab master` make of their options before they render
// (UsageError naming the option), without rendering or writing anything: `hab sweep` checks
// each run of its grid with them before it starts.
void check_render_options(const RenderOptions& options);
void check_sim_options(const SimOptions& options);
void check_master_options(const MasterOptions& options);
int run_scenes(const std::vector<std::string>& files);

// --- Checks and helpers shared by the commands (command_common.cpp) -----------------------

// spp must be a finite positive number no larger than a sample index can count.
void check_spp(double spp);
// The baselines and masters take whole samples per pixel: spp must be an integer.
uint32_t whole_spp(double spp, const std::string& what_needs_it);
// The analytic scenes and the Vulkan-rendered ones ("cornell"); the latter have no smooth region.
const AnalyticSceneEntry& scene_option(const std::string& name);
// A --scene value that is a scene file (docs/formats.md, "Scene files"): a path ending in .json.
// scene_option reads it (once per process; a bad file is a UsageError naming file, place and
// problem) and make_scene_renderer draws it with the Vulkan renderer.
bool is_scene_file(const std::string& scene);
// Every scene `hab scenes` lists, in order.
std::vector<const AnalyticSceneEntry*> all_scenes();
// --device: "list" prints the Vulkan devices (index, name, type, whether usable) and returns true.
bool list_devices_if_asked(const std::string& device);
// What the commands that render a scene pass on to the Vulkan renderer (each only for the
// Vulkan scenes; given for an analytic scene, a usage error).
struct SceneRendererOptions {
    std::string device;  // --device: "" chooses, else a device index
    // --splitting: stratified light samples per primary sample (a grid of a x b = splitting, a
    // the largest divisor <= sqrt(splitting), for every light); 0: the scene's own, as a scene
    // file gives it (the built-in Cornell box's is 1).
    int splitting = 0;
    // --shadow-resolution: texels per side of a shadow cube face, 1 to kMaxShadowResolution;
    // 0: the renderer's default (VulkanRendererOptions::shadow_resolution).
    int shadow_resolution = 0;
    // --coarse-shadow-resolution, resolved: VulkanRendererOptions::coarse_shadow_resolution (0: off).
    int coarse_shadow_resolution = 0;
};
inline constexpr int kMaxShadowResolution = 4096;
// What render and sim give the Vulkan renderer for --shadow-resolution: the value when given
// (`given` > 0), else the image's larger side rounded up to a power of two, at least 64 and at
// most kMaxShadowResolution (a face texel then spans about what an image pixel does: the
// trade-off study in docs/results.md measured no RMSE gained beyond it); 0 for an analytic
// scene when not given (no shadow maps).
int resolved_shadow_resolution(const SceneInfo& scene, int given, int width, int height);
// What they give it for --coarse-shadow-resolution: 0 for "off" and for an analytic scene, the
// count when given, else kDefaultCoarseShadowResolution; 0 too when it is `full` (the resolved
// --shadow-resolution: no level would change); a larger count is a usage error. The default
// is what docs/results.md ("Small passes at the price of their pixels") measured: 128 texels
// cost at most 3% display RMSE at 64 spp and saved 10-30% of the hierarchy's wall time.
inline constexpr int kDefaultCoarseShadowResolution = 128;
int resolved_coarse_shadow_resolution(const SceneInfo& scene, const std::string& given, int full);
// The scene's renderer: the CPU integrand of an analytic scene, or the Vulkan renderer.
std::unique_ptr<Renderer> make_scene_renderer(const SceneInfo& scene, std::shared_ptr<const Sampler> sampler,
                                              const SceneRendererOptions& options = {});
// What a scene's image depends on besides the command's options, as a cache key: the content
// key of a Vulkan scene as drawn (raster/scene_hash.hpp: every triangle, light, texture and
// pose, with --splitting applied; 0 keeps the scene's own), or "analytic-<name>" for a CPU scene.
std::string scene_content_key(const SceneInfo& scene, int splitting);
// The area lights of a Vulkan scene (0 for an analytic scene).
int scene_lights(const SceneInfo& scene);
// Every check make_scene_renderer and hierarchies_option make, for the scene, without making
// the renderer; returns what hierarchies_option would.
int check_scene_renderer_options(const SceneInfo& scene, const SceneRendererOptions& options,
                                 const std::string& hierarchy);
// --shadow-resolution on `command` into `value` (0 when not given).
// --coarse-shadow-resolution on it into `coarse` (empty when not given).
void add_shadow_resolution_option(CLI::App* command, int& value, std::string& coarse);
// Whether the Vulkan renderer draws the scene (the Cornell box, a scene file).
bool is_vulkan_scene(const SceneInfo& scene);
// Lines describing the renderer's own work (the Vulkan device, passes, NaN/Inf replaced); empty
// for the CPU scenes.
std::vector<std::string> renderer_report(const Renderer& renderer);
// --hierarchy: "per-light" (ALGORITHM.md §7: each area light its own integral with its own
// hierarchy, the images summed), "single" (one hierarchy for the sum), or "" (per-light when
// the scene has more than one light). Returns the number of hierarchies: the renderer's lights
// when per light, else 0 (one hierarchy over all lights). Per light needs a Vulkan scene.
int hierarchies_option(const std::string& hierarchy, const Renderer& renderer);
// One Renderer per light of a Vulkan renderer (views of it: it must outlive them).
std::vector<std::unique_ptr<Renderer>> light_renderers(Renderer& renderer, int lights);
// The per-light reconstructions combined: the images, flag and reason counts and costs summed.
struct PerLightSum {
    Image image;  // W x H: the sum of the cropped per-light images, added in light order
    uint64_t shaded_samples = 0;
    uint64_t failsafe_extra_samples = 0;
    std::array<uint64_t, kPointFlagCount> flags{};  // over the padded image, all hierarchies
    std::array<uint64_t, kLocalizationReasons.size()> reasons{};  // points per row of kLocalizationReasons, all hierarchies
    std::vector<uint64_t> per_light_localized;  // LOCAL + FAILSAFE points per light
};
PerLightSum sum_per_light(const std::vector<Reconstruction>& per_light);
// What make_scene_renderer takes for --splitting: the value when given (it must be >= 1), else 0
// (the scene's own); without the option object, the value unless it is the default 1.
int splitting_option_value(const CLI::Option* option, int value);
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
// --master: the image (std::runtime_error naming it when unreadable or not width x height);
// nothing when the path is empty.
std::optional<Image> master_option(const std::string& path, int width, int height);

// Registers the hierarchical method's options on `command`; `note` ends each description
// (render: " (hierarchical)").
void add_hierarchical_options(CLI::App* command, HierarchicalOptions& options, const std::string& note = "");
// Checks each value (UsageError naming the option) and fills the parameters for a budget of
// `spp`, with the defaults of the hierarchical method (`hierarchical`) or of a baseline;
// validate() and the lattice are the caller's.
HierarchicalParams hierarchical_params_option(const HierarchicalOptions& options, double spp, const SceneInfo& scene,
                                              bool hierarchical = true);
// UsageError unless the scene gives what the parameters need (D, primary passes); for a
// scene that does not, run --paper or --no-demodulate --no-geometry-criterion.
void require_scene_supports(const HierarchicalParams& params, const SceneInfo& scene);
// --nfail: a count, or "Cx" (C > 0) for max(1, round(C N)); empty: max(1, round(N)).
int n_fail_option(const std::string& text, double spp);
// A count of samples or a multiple "Cx" of the spp, as --nfail and --primary-spp take them:
// max(1, round(C N)) for a multiple; `option` names it in errors. Empty: nullopt.
std::optional<int> samples_option(const char* option, const std::string& text, double spp);

// --view: a display view's name; the error view needs --master.
ViewMode view_option(const std::string& name, const std::string& master);

std::string format_number(double value);  // shortest text that reads back to the same double
std::string format_thresholds(const RgbT<double>& thresholds);

}  // namespace hab::cli

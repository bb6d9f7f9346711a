// `hab scenes`: the analytic scenes and what they need.
#include <fmt/format.h>

#include "cli/commands.hpp"

namespace hab::cli {

CLI::App* add_scenes_command(CLI::App& app) {
    return app.add_subcommand("scenes", "List the scenes with their size, sample dimensions and description");
}

int run_scenes() {
    fmt::print("{:<12} {:>11} {:>10} {:>6}  {}\n", "scene", "size", "dimensions", "L_max", "description");
    for (const AnalyticSceneEntry* entry : all_scenes()) {
        const SceneInfo& info = entry->info;
        fmt::print("{:<12} {:>11} {:>10} {:>6}  {}\n", info.name,
                   fmt::format("{}x{}", info.default_width, info.default_height), info.sample_dimensions,
                   info.radiance_bound, info.description);
    }
    return kExitSuccess;
}

}  // namespace hab::cli

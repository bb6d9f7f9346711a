// `hab scenes [FILE.json ...]`: the built-in scenes and the scene files named, and what they need.
#include <fmt/format.h>

#include "cli/commands.hpp"

namespace hab::cli {

CLI::App* add_scenes_command(CLI::App& app, std::vector<std::string>& files) {
    CLI::App* command =
        app.add_subcommand("scenes", "List the built-in scenes and the scene files given, with their size, sample "
                                     "dimensions and description");
    command->add_option("files", files, "Scene files (FILE.json, docs/formats.md) to read and describe too");
    return command;
}

int run_scenes(const std::vector<std::string>& files) {
    std::vector<const AnalyticSceneEntry*> entries = all_scenes();
    for (const std::string& file : files) {  // every file read (and checked) before anything is printed
        if (!is_scene_file(file)) throw UsageError("'" + file + "' is not a scene file (a path ending in .json)");
        try {
            entries.push_back(&scene_option(file));
        } catch (const UsageError& error) {  // scene_option names the option --scene: here it is the argument
            const std::string what = error.what();
            throw UsageError(what.starts_with("--scene: ") ? what.substr(9) : what);
        }
    }
    fmt::print("{:<12} {:>11} {:>10} {:>6}  {}\n", "scene", "size", "dimensions", "L_max", "description");
    for (size_t k = 0; k < entries.size(); ++k) {
        const SceneInfo& info = entries[k]->info;
        const bool from_file = k >= entries.size() - files.size();
        const std::string name = from_file ? files[k - (entries.size() - files.size())] : info.name;
        fmt::print("{:<12} {:>11} {:>10} {:>6}  {}\n", name,
                   fmt::format("{}x{}", info.default_width, info.default_height), info.sample_dimensions,
                   info.radiance_bound, info.description);
    }
    if (files.empty()) fmt::print("scene files: --scene FILE.json (docs/formats.md); `hab scenes FILE.json ...` describes them\n");
    return kExitSuccess;
}

}  // namespace hab::cli

#include "cli/flip.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cli/subprocess.hpp"
#include "hw_model/error_measures.hpp"

namespace hab::cli {

namespace fs = std::filesystem;

FlipResult flip_error(const Image& image, const Image& master) {
    const std::string python = project_python();
    const std::string script = project_tool("flip_error.py");
    if (!fs::exists(python)) return {std::nullopt, "no Python at " + python + " (run tools/install-deps, or set HAB_PYTHON)"};
    if (!fs::exists(script)) return {std::nullopt, "no " + script};
    // Both display images through the pipe: no file to leave behind.
    std::string input = std::to_string(image.width) + " " + std::to_string(image.height) + "\n";
    for (const Image* which : {&master, &image}) {
        const Image display = display_image(*which);
        input.append(reinterpret_cast<const char*>(display.pixels.data()), display.pixels.size() * sizeof(Rgb));
    }
    const Subprocess run = run_program_piped(python, {script}, input);
    try {
        const nlohmann::json doc = nlohmann::json::parse(run.out);
        if (doc.contains("flip")) return {doc.at("flip").get<double>(), ""};
        if (doc.contains("error")) return {std::nullopt, doc.at("error").get<std::string>()};
    } catch (const nlohmann::json::exception&) {
    }
    return {std::nullopt, "tools/flip_error.py failed (exit " + std::to_string(run.exit_code) + "): " + run.err};
}

}  // namespace hab::cli

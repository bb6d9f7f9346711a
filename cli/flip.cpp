#include "cli/flip.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cli/subprocess.hpp"
#include "hw_model/error_measures.hpp"

namespace hab::cli {

namespace fs = std::filesystem;

namespace {

// A private scratch folder, removed with everything in it when it goes.
struct ScratchDirectory {
    fs::path path;
    ScratchDirectory() {
        std::string pattern = (fs::temp_directory_path() / "hab-flip-XXXXXX").string();
        if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("FLIP: cannot make a scratch directory");
        path = pattern;
    }
    ~ScratchDirectory() {
        std::error_code ignored;
        fs::remove_all(path, ignored);
    }
};

}  // namespace

FlipResult flip_error(const Image& image, const Image& master) {
    const std::string python = project_python();
    const std::string script = project_tool("flip_error.py");
    if (!fs::exists(python)) return {std::nullopt, "no Python at " + python + " (run tools/install-deps, or set HAB_PYTHON)"};
    if (!fs::exists(script)) return {std::nullopt, "no " + script};
    const ScratchDirectory scratch;
    const fs::path input = scratch.path / "images";
    {
        std::ofstream out(input, std::ios::binary);
        out << image.width << " " << image.height << "\n";
        for (const Image* which : {&master, &image}) {
            const Image display = display_image(*which);
            out.write(reinterpret_cast<const char*>(display.pixels.data()),
                      static_cast<std::streamsize>(display.pixels.size() * sizeof(Rgb)));
        }
        if (!out.flush()) return {std::nullopt, "cannot write the images for FLIP to " + input.string()};
    }
    const Subprocess run = run_program(python, {script}, scratch.path, input);
    try {
        const nlohmann::json doc = nlohmann::json::parse(run.out);
        if (doc.contains("flip")) return {doc.at("flip").get<double>(), ""};
        if (doc.contains("error")) return {std::nullopt, doc.at("error").get<std::string>()};
    } catch (const nlohmann::json::exception&) {
    }
    return {std::nullopt, "tools/flip_error.py failed (exit " + std::to_string(run.exit_code) + "): " + run.err};
}

}  // namespace hab::cli

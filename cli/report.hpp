#pragma once
// What `render`, `sim` and `master` report: the text lines they print and the same figures,
// typed, in the --report JSON (docs/formats.md, "Reports"), which `hab sweep` reads.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/exr_io.hpp"
#include "cli/flip.hpp"
#include "hw_model/error_measures.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/renderer.hpp"

namespace hab::cli {

using ordered_json = nlohmann::ordered_json;

// Writes `text` to "<path>.tmp-<pid>" and renames it over `path` once complete (std::runtime_error
// naming the path when it cannot).
void write_text_file(const std::string& path, const std::string& text);
// FNV-1a (64 bits) of `text` as 16 hex digits: the sweep file's hash, a master's cache key.
std::string fnv1a_hex(const std::string& text);

// The image attributes of the hierarchical parameters: only those the method used (criterion
// 4's thresholds only when it is on, N_g only with primary passes).
void add_hierarchical_attributes(ExrAttributes& attributes, const HierarchicalParams& params);
// The resolved parameters, every one.
ordered_json parameters_json(const HierarchicalParams& params);

// A reconstruction's counts: N_l, samples (light and primary), flags, reasons, criterion 4's parts.
ordered_json reconstruction_json(const Reconstruction& r);
// The text lines of the same (the points' shares and the reasons' counts).
std::vector<std::string> reconstruction_lines(const Reconstruction& r);
// The point, reason and part counts of several reconstructions (one per light) summed.
ordered_json summed_counts_json(const std::vector<Reconstruction>& per_light);

// The renderer's own work (Vulkan: the device, passes, shadow cubes, submissions); null for the
// CPU scenes.
ordered_json renderer_json(const Renderer& renderer);

// ALGORITHM.md §11 against a master: RMSE, display RMSE, relMSE, FLIP, RMSE without the
// emitters' own pixels (the mask from the scene's primary passes).
struct MeasuredErrors {
    ErrorMeasures measures;
    FlipResult flip;
};
MeasuredErrors measure_errors(Renderer& renderer, const Image& image, const Image& master);
std::vector<std::string> error_lines(const MeasuredErrors& errors);
ordered_json errors_json(const MeasuredErrors& errors);

}  // namespace hab::cli

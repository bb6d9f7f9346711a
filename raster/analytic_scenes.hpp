#pragma once
// The analytic CPU scenes (exact per sample), selectable by name.
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "hw_model/renderer.hpp"
#include "hw_model/sampler.hpp"

namespace hab {

// A pixel rectangle [x0, x1) x [y0, y1) of the unpadded image.
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct AnalyticSceneEntry {
    SceneInfo info;
    // The part of a W x H rendering where the integrand is smooth (no shadow boundary, edge or
    // texture), for the test that hierarchical sampling wins there; empty when there is none.
    std::optional<PixelRect> (*smooth_region)(int width, int height);
};

// Every analytic scene, in a fixed order ("scanline", "softshadow").
const std::vector<AnalyticSceneEntry>& analytic_scenes();
// Throws std::invalid_argument naming the unknown scene and the known ones.
const AnalyticSceneEntry& find_analytic_scene(std::string_view name);

// The scene's renderer, using `sampler` (which must have the scene's sample_dimensions).
std::unique_ptr<Renderer> make_analytic_scene(std::string_view name, std::shared_ptr<const Sampler> sampler);

}  // namespace hab

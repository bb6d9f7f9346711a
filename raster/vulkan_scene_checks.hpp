#pragma once
// What the Vulkan renderer can draw, checked before any device work: the sample dimensions the
// scene's effects need against its sampler, the shaders' fixed limits (lights, light samples,
// animated objects, textures: shaders/shared_layout.h), every index a triangle holds, the thin
// lens, the selected light. Throws std::invalid_argument naming the scene and the problem.
#include "hw_model/sampler.hpp"
#include "raster/vulkan_scene.hpp"

namespace hab {

void check_renderable_scene(const TriangleScene& scene, const Sampler* sampler, const SampleLayout& layout,
                            int selected_light);

}  // namespace hab

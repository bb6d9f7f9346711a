#include "raster/scene_registry.hpp"

#include <cstdint>
#include <stdexcept>

#include <fmt/format.h>

#include "raster/cornell_box.hpp"
#include "raster/scene_file.hpp"
#include "shaders/shared_layout.h"

namespace hab {

void SceneSource::check_splitting(int splitting) const {
    if (splitting < 0 || splitting > HAB_MAX_SPLITTING) {
        throw std::invalid_argument(fmt::format("must be 1 to {} light samples, got {}", HAB_MAX_SPLITTING, splitting));
    }
    if (splitting > 0 && triangles != nullptr) {  // given (0: the scene's own; the built-in Cornell box's is 1)
        const int64_t total = static_cast<int64_t>(splitting) * static_cast<int64_t>(triangles->lights.size());
        if (total > HAB_MAX_LIGHT_SAMPLES) {
            throw std::invalid_argument(fmt::format("{} light samples for each of the {} lights is more than {} in all",
                                                    splitting, triangles->lights.size(), HAB_MAX_LIGHT_SAMPLES));
        }
    }
}

TriangleScene SceneSource::drawn(int splitting) const {
    check_splitting(splitting);
    TriangleScene scene = *triangles;
    if (splitting > 0) {
        int rows = 1;
        for (int a = 1; a * a <= splitting; ++a) {
            if (splitting % a == 0) rows = a;
        }
        for (QuadLight& light : scene.lights) {
            light.splitting_u = splitting / rows;
            light.splitting_v = rows;
        }
    }
    return scene;
}

std::unique_ptr<Renderer> SceneSource::make_renderer(std::shared_ptr<const Sampler> sampler,
                                                     const VulkanRendererOptions& options, int splitting) const {
    if (!vulkan()) return make_analytic_scene(entry.info.name, std::move(sampler));
    return std::make_unique<VulkanRenderer>(drawn(splitting), std::move(sampler), options);
}

SceneRegistry::SceneRegistry() {
    for (const AnalyticSceneEntry& entry : analytic_scenes()) {
        auto source = std::make_unique<SceneSource>();
        source->kind = SceneKind::analytic;
        source->entry = entry;
        builtins_.push_back(std::move(source));
    }
    auto cornell = std::make_unique<SceneSource>();
    cornell->kind = SceneKind::builtin_vulkan;
    cornell->triangles = std::make_unique<const TriangleScene>(make_cornell_box());
    cornell->entry = AnalyticSceneEntry{cornell->triangles->info, nullptr};
    builtins_.push_back(std::move(cornell));
}

bool SceneRegistry::is_scene_file(const std::string& name) { return name.size() > 5 && name.ends_with(".json"); }

const SceneSource& SceneRegistry::find(const std::string& name_or_file) {
    if (is_scene_file(name_or_file)) {
        if (auto it = files_.find(name_or_file); it != files_.end()) return *it->second;
        auto source = std::make_unique<SceneSource>();
        source->kind = SceneKind::scene_file;
        source->triangles = std::make_unique<const TriangleScene>(load_scene_file(name_or_file));
        source->entry = AnalyticSceneEntry{source->triangles->info, nullptr};
        return *files_.emplace(name_or_file, std::move(source)).first->second;
    }
    std::string known;
    for (const auto& source : builtins_) {
        if (source->entry.info.name == name_or_file) return *source;
        known += (known.empty() ? "" : ", ") + source->entry.info.name;
    }
    throw std::invalid_argument("unknown scene '" + name_or_file + "' (known: " + known + "; or a scene file FILE.json)");
}

const SceneSource* SceneRegistry::source_of(const SceneInfo& info) const {
    for (const auto& [path, source] : files_) {
        if (&source->entry.info == &info) return source.get();
    }
    for (const auto& source : builtins_) {
        if (&source->entry.info == &info || source->entry.info.name == info.name) return source.get();
    }
    return nullptr;
}

std::vector<const SceneSource*> SceneRegistry::builtins() const {
    std::vector<const SceneSource*> out;
    for (const auto& source : builtins_) out.push_back(source.get());
    return out;
}

}  // namespace hab

#pragma once
// Every scene hab can draw, each with its kind: the analytic scenes (CPU integrands), the
// built-in Vulkan scene (the Cornell box, built once), and scene files (read and checked once
// per registry, then kept). The commands find scenes here and ask a scene's source for its kind
// and its triangles; nothing else tells scenes apart. Adding a built-in scene kind is one entry
// in the constructor (scene_registry.cpp).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "raster/analytic_scenes.hpp"
#include "raster/vulkan_renderer.hpp"
#include "raster/vulkan_scene.hpp"

namespace hab {

enum class SceneKind {
    analytic,        // a CPU integrand (raster/analytic_scenes.hpp)
    builtin_vulkan,  // triangles built in C++ (the Cornell box), drawn by the Vulkan renderer
    scene_file,      // triangles from a scene file (docs/formats.md, "Scene files")
};

struct SceneSource {
    SceneKind kind = SceneKind::analytic;
    AnalyticSceneEntry entry{};                      // its SceneInfo (and an analytic scene's smooth region)
    std::unique_ptr<const TriangleScene> triangles;  // the Vulkan kinds: what the renderer draws
    bool vulkan() const { return kind != SceneKind::analytic; }
    // A Vulkan scene's limits for a splitting of `splitting` light samples per light (0: the
    // scene's own): 1 to HAB_MAX_SPLITTING, and every light's samples together at most
    // HAB_MAX_LIGHT_SAMPLES (the shadow cubes of a pass). Throws std::invalid_argument saying which.
    void check_splitting(int splitting) const;
    // The triangles as the Vulkan renderer draws them with `splitting` (checked) applied: a x b
    // strata per light, a the largest divisor <= sqrt(splitting); 0 keeps the scene's own.
    TriangleScene drawn(int splitting) const;
    // The scene's renderer: its CPU integrand (analytic), or the Vulkan renderer drawing
    // drawn(splitting) with `options`. `sampler` must have the scene's sample dimensions.
    std::unique_ptr<Renderer> make_renderer(std::shared_ptr<const Sampler> sampler, const VulkanRendererOptions& options,
                                            int splitting) const;
};

class SceneRegistry {
public:
    SceneRegistry();

    // A path ending in .json names a scene file.
    static bool is_scene_file(const std::string& name);
    // A built-in scene by name, or a scene file by path (read once). Throws SceneFileError for a
    // bad file, std::invalid_argument "unknown scene 'X' (known: …; or a scene file FILE.json)".
    const SceneSource& find(const std::string& name_or_file);
    // The source of `info`: the one whose entry holds it (an info find returned), else the
    // built-in scene of that name; nullptr for neither.
    const SceneSource* source_of(const SceneInfo& info) const;
    // The built-in scenes in `hab scenes` order: the analytic ones, then the Cornell box.
    std::vector<const SceneSource*> builtins() const;

private:
    std::vector<std::unique_ptr<SceneSource>> builtins_;
    std::map<std::string, std::unique_ptr<SceneSource>> files_;
};

}  // namespace hab

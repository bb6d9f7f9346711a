#include "raster/vulkan_scene_checks.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "shaders/shared_layout.h"

namespace hab {
namespace {

std::string finite_text(double v) { return std::to_string(v); }

}  // namespace

void check_renderable_scene(const TriangleScene& scene, const Sampler* sampler, const SampleLayout& layout,
                            int selected_light) {
    const std::string name = "scene '" + scene.info.name + "'";
    if (!sampler) throw std::invalid_argument(name + " needs a sampler");
    // The dimensions are the scene's (sample_layout), never a fixed maximum.
    std::string parts = "2 pixel";
    if (layout.light >= 0) parts += " + 2 light";
    if (layout.lens >= 0) parts += " + 2 lens";
    if (layout.time >= 0) parts += " + 1 time";
    const std::string expected = std::to_string(layout.dimensions) + " sample dimensions (" + parts + ")";
    if (scene.info.sample_dimensions != layout.dimensions) {
        throw std::invalid_argument(name + " declares " + std::to_string(scene.info.sample_dimensions) +
                                    " sample dimensions but needs " + expected);
    }
    if (sampler->dimensions() != layout.dimensions) {
        throw std::invalid_argument(name + " needs " + expected + " but the sampler has " +
                                    std::to_string(sampler->dimensions()));
    }
    if (scene.triangles.empty()) throw std::invalid_argument(name + " has no triangles");
    if (scene.lights.size() > HAB_MAX_LIGHTS) {
        throw std::invalid_argument(name + " has " + std::to_string(scene.lights.size()) + " lights; at most " +
                                    std::to_string(HAB_MAX_LIGHTS) + " are rendered (HAB_MAX_LIGHTS)");
    }
    int total = 0;
    for (size_t j = 0; j < scene.lights.size(); ++j) {
        const QuadLight& l = scene.lights[j];
        if (l.splitting_u < 1 || l.splitting_v < 1 || l.splitting() > HAB_MAX_SPLITTING) {
            throw std::invalid_argument(name + ": light " + std::to_string(j) + " splitting " +
                                        std::to_string(l.splitting_u) + "x" + std::to_string(l.splitting_v) +
                                        " must be 1 to " + std::to_string(HAB_MAX_SPLITTING) + " light samples");
        }
        total += l.splitting();
    }
    if (total > HAB_MAX_LIGHT_SAMPLES) {
        throw std::invalid_argument(name + ": its lights take " + std::to_string(total) +
                                    " light samples (shadow cubes) per sample together; at most " +
                                    std::to_string(HAB_MAX_LIGHT_SAMPLES) + " (HAB_MAX_LIGHT_SAMPLES)");
    }
    if (scene.animated.size() > HAB_MAX_OBJECTS) {
        throw std::invalid_argument(name + " has " + std::to_string(scene.animated.size()) +
                                    " animated objects; at most " + std::to_string(HAB_MAX_OBJECTS) +
                                    " (HAB_MAX_OBJECTS)");
    }
    for (const AnimatedTransform& a : scene.animated) {
        for (int c = 0; c < 3; ++c) {
            const double s0 = a.open.scale[c], s1 = a.close.scale[c];
            if (!(s0 * s1 > 0.0) || !std::isfinite(s0) || !std::isfinite(s1)) {
                throw std::invalid_argument(name + ": animated object '" + a.name +
                                            "': each scale component must be non-zero with the same sign at the open "
                                            "and the close, got " + finite_text(s0) + " and " + finite_text(s1));
            }
        }
    }
    if (scene.textures.size() > HAB_MAX_TEXTURES) {
        throw std::invalid_argument(name + " has " + std::to_string(scene.textures.size()) + " textures; at most " +
                                    std::to_string(HAB_MAX_TEXTURES) + " (HAB_MAX_TEXTURES)");
    }
    size_t texel_floats = 0;
    for (const Texture& t : scene.textures) {
        if (t.width < 1 || t.height < 1 ||
            t.rgb.size() != static_cast<size_t>(t.width) * static_cast<size_t>(t.height) * 3) {
            throw std::invalid_argument(name + ": texture '" + t.source + "' is " + std::to_string(t.width) + "x" +
                                        std::to_string(t.height) + " with " + std::to_string(t.rgb.size()) +
                                        " floats (3 per texel expected)");
        }
        texel_floats += t.rgb.size();
    }
    if (texel_floats > (size_t{1} << 30)) throw std::invalid_argument(name + ": textures larger than 4 GiB");
    for (size_t k = 0; k < scene.triangles.size(); ++k) {
        const SceneTriangle& t = scene.triangles[k];
        const std::string tri = name + ": triangle " + std::to_string(k);
        if (t.texture < -1 || t.texture >= static_cast<int>(scene.textures.size())) {
            throw std::invalid_argument(tri + " has texture " + std::to_string(t.texture) + " of " +
                                        std::to_string(scene.textures.size()));
        }
        if (t.object < -1 || t.object >= static_cast<int>(scene.animated.size())) {
            throw std::invalid_argument(tri + " has animated object " + std::to_string(t.object) + " of " +
                                        std::to_string(scene.animated.size()));
        }
        if (t.emitter && (t.light < 0 || t.light >= static_cast<int>(scene.lights.size()))) {
            throw std::invalid_argument(tri + " is an emitter of light " + std::to_string(t.light) + " but the scene has " +
                                        std::to_string(scene.lights.size()) + " lights");
        }
        if (t.emitter && t.object >= 0) {
            throw std::invalid_argument(tri + " is an emitter on an animated object; lights do not move");
        }
    }
    const Camera& c = scene.camera;
    if (!std::isfinite(c.aperture_radius) || c.aperture_radius < 0.0) {
        throw std::invalid_argument(name + ": aperture radius must be a finite number >= 0, got " +
                                    finite_text(c.aperture_radius));
    }
    if (c.thin_lens() && !(std::isfinite(c.focus_distance) && c.focus_distance > 0.0)) {
        throw std::invalid_argument(name + ": a thin lens needs a positive focus distance, got " +
                                    finite_text(c.focus_distance));
    }
    if (selected_light < -1 || selected_light >= static_cast<int>(scene.lights.size())) {
        throw std::invalid_argument(name + ": light " + std::to_string(selected_light) + " selected but the scene has " +
                                    std::to_string(scene.lights.size()) + " lights");
    }
}

}  // namespace hab

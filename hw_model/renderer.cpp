#include "hw_model/renderer.hpp"

#include <stdexcept>
#include <string>

namespace hab {

std::vector<Pixel> resolve_pixels(const Lattice& lattice, const PixelSet& set) {
    if (set.whole_level) {
        if (set.level < 0 || set.level > lattice.levels()) {
            throw std::invalid_argument("lattice level " + std::to_string(set.level) + " is outside [0, " +
                                        std::to_string(lattice.levels()) + "]");
        }
        return lattice.lattice_points(set.level);
    }
    for (const Pixel& p : set.pixels) {
        if (!lattice.contains(p)) {
            throw std::invalid_argument("pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                                        ") is outside the padded image of " + std::to_string(lattice.padded_width()) +
                                        "x" + std::to_string(lattice.padded_height()));
        }
    }
    return set.pixels;
}

void require_split_shading(const SceneInfo& scene) {
    if (!scene.splits_shading) {
        throw std::invalid_argument("scene '" + scene.name +
                                    "': its shader does not split Ls = Le + rho D, so it cannot be demodulated");
    }
}

void require_primary_passes(const SceneInfo& scene) {
    if (!scene.primary_passes) {
        throw std::invalid_argument("scene '" + scene.name + "' gives no primary passes (depth, normal, object, albedo)");
    }
}

void Renderer::primary(const Lattice&, const ShadeRequest&, PrimaryResult&) {
    throw std::invalid_argument("scene '" + scene().name + "' gives no primary passes (depth, normal, object, albedo)");
}

}  // namespace hab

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

}  // namespace hab

#include "hw_model/pyramid_snapshot.hpp"

namespace hab {

PyramidSnapshot snapshot_of(const Reconstruction& r) {
    const Lattice& lattice = r.lattice;
    PyramidSnapshot snapshot;
    snapshot.padded_width = lattice.padded_width();
    snapshot.padded_height = lattice.padded_height();
    for (int l = 0; l <= lattice.levels(); ++l) {
        LevelSnapshot level;
        level.level = l;
        level.stride = lattice.stride(l);
        level.width = lattice.level_width(l);
        level.height = lattice.level_height(l);
        level.n = r.n_per_level[static_cast<size_t>(l)];
        const auto& estimates = r.level_estimates[static_cast<size_t>(l)];
        const bool estimated = !estimates.mean.empty();
        const std::vector<Pixel> points = lattice.lattice_points(l);
        for (size_t k = 0; k < points.size(); ++k) {
            const Pixel p = points[k];
            const bool own = lattice.level_of(p) == l;
            level.reconstructed.push_back(r.padded.at(p.x, p.y));
            level.estimate.push_back(estimated ? estimates.mean[k] : Rgb{});
            level.min.push_back(estimated ? estimates.min[k] : Rgb{});
            level.max.push_back(estimated ? estimates.max[k] : Rgb{});
            level.samples.push_back(r.samples[lattice.padded_index(p)]);
            level.corrector.push_back(own ? r.corrector.at(p.x, p.y) : Rgb{});
            level.flags.push_back(r.flags[lattice.padded_index(p)]);
        }
        snapshot.levels.push_back(std::move(level));
    }
    return snapshot;
}

}  // namespace hab

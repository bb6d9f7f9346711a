#include "hw_model/pyramid_snapshot.hpp"

#include <algorithm>

#include <cmath>
#include <limits>

namespace hab {

void set_z_entry(LevelSnapshot& level, size_t index, const ZAggregate& z) {
    const float inf = std::numeric_limits<float>::infinity();
    level.z_min[index] = z.izmax > 0.0f ? 1.0f / z.izmax : inf;
    level.z_max[index] = z.izmin > 0.0f ? 1.0f / z.izmin : inf;
    level.z_id[index] = static_cast<float>(z.id);
    level.z_cone[index] = std::acos(std::clamp(z.nmin, -1.0f, 1.0f)) * (180.0f / 3.14159265358979f);
}

void reserve_optional_groups(LevelSnapshot& level, size_t points, bool demodulated, bool geometry) {
    if (demodulated) level.reflected.assign(points, Rgb{});
    if (geometry) {
        level.reasons.assign(points, 0u);
        for (std::vector<float>* v : {&level.z_min, &level.z_max, &level.z_id, &level.z_cone}) v->assign(points, 0.0f);
    }
}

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
        const bool geometry = !r.z_pyramid.levels.empty();
        reserve_optional_groups(level, points.size(), r.demodulated, geometry);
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
            if (r.demodulated) level.reflected[k] = r.reflected.at(p.x, p.y);
            if (geometry) {
                level.reasons[k] = r.reasons[lattice.padded_index(p)];
                if (own && l >= 1) set_z_entry(level, k, r.z_pyramid.at(lattice, p, l));
            }
        }
        snapshot.levels.push_back(std::move(level));
    }
    return snapshot;
}

}  // namespace hab

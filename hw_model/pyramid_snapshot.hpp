#pragma once
// The pyramid at one moment, level by level: what a per-level dump holds (docs/formats.md).
// The golden model and the controller model both produce one; nothing here does I/O.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/golden_model.hpp"

namespace hab {

// Every point of Λ_l, old points included, in level raster order: point (a, b) is pixel
// (a * stride, b * stride) of the padded image.
struct LevelSnapshot {
    int level = 0;
    int stride = 1;
    int width = 0;   // points per row of Λ_l
    int height = 0;  // rows of Λ_l
    uint32_t n = 0;  // N_l
    std::vector<Rgb> reconstructed;  // L̂ (0 where not yet reconstructed)
    std::vector<Rgb> estimate;       // E_l (0 where N_l = 0)
    std::vector<Rgb> min, max;       // min_l, max_l over the same samples
    std::vector<uint32_t> samples;   // samples shaded at the point so far
    std::vector<Rgb> corrector;      // λ of the level's new points (0 elsewhere)
    std::vector<PointFlag> flags;    // the point's flag (its own level's decision)
    // ALGORITHM.md §9-§10, each empty when the run did not have it:
    std::vector<Rgb> reflected;      // demodulated: D̂, what the hierarchy ran on
    std::vector<uint32_t> reasons;   // geometry criterion on: LocalizationReason bits of the point
    // Z_l(p) of the level's new points (l >= 1; 0 elsewhere): the depth range zmin, zmax (+inf
    // where something of the support hits nothing), the object id (-1 nothing, -2 mixed) and
    // the normal cone's half angle acos(nmin) in degrees.
    std::vector<float> z_min, z_max, z_id, z_cone;

    bool has_z() const { return !z_min.empty(); }
};

// Z_l(p) as a dump holds it (depth range, id, cone angle) into `level` at `index`.
void set_z_entry(LevelSnapshot& level, size_t index, const ZAggregate& z);
// Sizes the optional groups of a level of `points` points for what the run had.
void reserve_optional_groups(LevelSnapshot& level, size_t points, bool demodulated, bool geometry);

struct PyramidSnapshot {
    int padded_width = 0;
    int padded_height = 0;
    int64_t pass = -1;  // the pass after which it was taken; -1: the end of the frame
    std::vector<std::pair<std::string, std::string>> attributes;  // scene, sampler, seed, parameters
    std::vector<LevelSnapshot> levels;
};

// The state at the end of a golden-model reconstruction.
PyramidSnapshot snapshot_of(const Reconstruction& reconstruction);

}  // namespace hab

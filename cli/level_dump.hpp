#pragma once
// Per-level dumps of the pyramid: one multipart OpenEXR file, one part per level
// (docs/formats.md). All parts share the padded image as display window; part l's data window
// is (0, 0) – (level width - 1, level height - 1), its pixel (a, b) lattice point
// (a s_l, b s_l).
#include <string>

#include "hw_model/pyramid_snapshot.hpp"

namespace hab {

// Written to a temporary name and renamed, like every output. Throws std::runtime_error
// naming the path on failure.
void write_level_dump(const std::string& path, const PyramidSnapshot& snapshot);

// Reads a dump back. Throws std::runtime_error naming the path when it is not a hab dump
// (a part or channel missing, levels out of order).
PyramidSnapshot read_level_dump(const std::string& path);

// The W x H of the image a dump belongs to (its hab.width and hab.height), else the padded size.
std::pair<int, int> dump_image_size(const PyramidSnapshot& snapshot);

}  // namespace hab

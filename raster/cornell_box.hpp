#pragma once
// The Cornell box exactly as Mitsuba 3 defines it (`mitsuba.cornell_box()`, mitsuba 3.9.1 on
// PyPI): five white/red/green rectangles, two white cubes, the ceiling area light and the
// perspective camera, with the reflectances and the emitted radiance of that dictionary.
#include "raster/vulkan_scene.hpp"

namespace hab {

// name "cornell", 4 sample dimensions (2 pixel + 2 light), 256x256 as Mitsuba's film.
const SceneInfo& cornell_box_info();
TriangleScene make_cornell_box();

}  // namespace hab

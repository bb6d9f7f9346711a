#pragma once
// The JSON scene file (docs/formats.md, "Scene files"): meshes (OBJ, glTF), diffuse materials
// and textures, a thin-lens camera, quad area lights with splitting, animated transforms.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "raster/vulkan_scene.hpp"

namespace hab {

// A bad scene file: what() is "<file>: <place>: <problem>", the place a JSON pointer into the
// scene file (/objects/2/transform/scale) or a line of a mesh file (mesh.obj:12).
class SceneFileError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// What loading noticed without refusing the file.
struct SceneFileStats {
    size_t degenerate_triangles_dropped = 0;  // zero-area mesh triangles, left out
};

// Reads and checks `file`; meshes and textures are found relative to its directory.
TriangleScene load_scene_file(const std::filesystem::path& file, SceneFileStats* stats = nullptr);

// The same from text already read: `source_name` names it in messages, `base_directory`
// resolves relative mesh and texture paths. Throws SceneFileError for every problem (never
// crashes, whatever the bytes: the fuzz target calls this).
TriangleScene parse_scene_file(std::string_view json_text, const std::filesystem::path& base_directory,
                               const std::string& source_name, SceneFileStats* stats = nullptr);

}  // namespace hab

#pragma once
// The mesh and texture loaders behind the scene file (raster/scene_file.cpp): OBJ through
// tinyobjloader, glTF 2.0 through tinygltf, PNG/JPEG through stb_image. Every problem is a
// SceneFileError "<scene file>: <mesh file:line or mesh file#/json/pointer>: <problem>".
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "raster/scene_file.hpp"
#include "raster/vulkan_scene.hpp"

namespace hab::scene_detail {

// Limits (docs/formats.md, "Scene files").
inline constexpr std::uintmax_t kMaxMeshFileBytes = 256ull << 20;
inline constexpr size_t kMaxTriangles = size_t{1} << 20;       // all objects together
inline constexpr int kMaxTextureSide = 8192;
inline constexpr long long kMaxTextureTexels = 1ll << 24;
inline constexpr double kMaxCoordinate = 1e6;                   // |any position or length|

// What a message quotes from a file: at most max_bytes bytes (then "…"), control bytes
// escaped as \xNN.
std::string excerpt(std::string_view text, size_t max_bytes = 100);

// A material a mesh file names itself (glTF's baseColorFactor and baseColorTexture).
struct MeshMaterial {
    Vec3f reflectance{1.0, 1.0, 1.0};
    int image = -1;  // index into LoadedMesh::images, or -1
};

// An encoded image a mesh file carries or refers to (decoded by decode_texture).
struct MeshImage {
    std::string source;  // for messages: "model.gltf#/images/0"
    std::vector<unsigned char> bytes;
};

struct MeshTriangle {
    std::array<Vec3f, 3> p;
    std::array<Vec2d, 3> uv{};
    int material = -1;  // index into LoadedMesh::materials, or -1: the mesh file names none
};

struct LoadedMesh {
    std::vector<MeshTriangle> triangles;  // non-degenerate, counter-clockwise seen from the front
    std::vector<MeshMaterial> materials;
    std::vector<MeshImage> images;
    size_t degenerate_dropped = 0;
};

// `scene_name` prefixes every message; `display` is the mesh path as the scene file wrote it.
// `triangle_budget` is how many triangles the scene may still take.
LoadedMesh load_obj(const std::filesystem::path& file, const std::string& scene_name, const std::string& display,
                    size_t triangle_budget);
LoadedMesh load_gltf(const std::filesystem::path& file, const std::string& scene_name, const std::string& display,
                     size_t triangle_budget);

// Decodes PNG/JPEG bytes to a linear-RGB texture (sRGB transfer curve undone when `srgb`).
// Throws SceneFileError(prefix + problem).
Texture decode_texture(const unsigned char* bytes, size_t size, const std::string& source, bool srgb,
                       const std::string& prefix);

// The whole file, or SceneFileError(prefix + "cannot read ...") / over `limit` bytes.
std::vector<unsigned char> read_file_bytes(const std::filesystem::path& file, std::uintmax_t limit,
                                           const std::string& prefix);

// A triangle's unit geometric normal (p1 - p0) x (p2 - p0), normalized; false when degenerate.
bool triangle_normal(const std::array<Vec3f, 3>& p, Vec3f& normal);

}  // namespace hab::scene_detail

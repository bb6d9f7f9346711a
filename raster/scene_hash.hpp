#pragma once
// A digest of everything in a triangle scene that can change its image: the triangles (corners,
// normals, albedo, uv, texture, animated object, object id, emitters), the camera, the lights
// (with their splitting), the textures' texels and the animated poses, and the scene's name and
// sample dimensions (written into every image). Masters are cached under it (`hab master
// --cache`, `hab sweep`), so a scene file, a mesh or a texture edited in place is never served
// an old master. FNV-1a (64 bits) over a fixed little-endian encoding of each value.
#include <cstdint>
#include <string>

#include "raster/vulkan_scene.hpp"

namespace hab {

uint64_t scene_content_hash(const TriangleScene& scene);
// 16 lowercase hex digits of scene_content_hash.
std::string scene_content_key(const TriangleScene& scene);

}  // namespace hab

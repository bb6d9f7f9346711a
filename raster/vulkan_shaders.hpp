#pragma once
// The SPIR-V of shaders/*, compiled by glslangValidator at build time and embedded in the
// binary (cmake/HabShaders.cmake). Names are the source file names: "scene.vert", ….
#include <cstdint>
#include <span>
#include <string_view>

namespace hab {

// Throws std::runtime_error naming `name` when no such shader was embedded.
std::span<const uint32_t> embedded_shader(std::string_view name);

}  // namespace hab

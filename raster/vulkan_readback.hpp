#pragma once
// The readback of a submission of passes, decoded into the renderer interface's results: the
// readback is pass-major (pass b's attachment a: the target region's RGBA32F pixels at
// ((b · attachments) + a) · region pixels), the results pixel-major (hw_model/renderer.hpp).
#include <cstdint>

#include "hw_model/renderer.hpp"
#include "raster/vulkan_camera.hpp"

namespace hab {

// Samples first .. first + count - 1 of a shading pass ((Ls, depth), and (D, 0) when
// `reflected`); a non-finite value is stored as 0. Returns the samples that held one.
uint64_t decode_shade(uint32_t first, uint32_t count, const float* data, const Target& target, bool reflected,
                      ShadeResult& out);
// Samples first .. first + count - 1 of a primary pass ((normal, depth), (albedo, object),
// (emission, 0)); an object of kNoObject (the clear value) is a miss.
void decode_primary(uint32_t first, uint32_t count, const float* data, const Target& target, PrimaryResult& out);

}  // namespace hab

#pragma once
// What the Vulkan renderer tests share: renderer options with the validation layer on, the
// check that it reported nothing, one-call shading, and bit-for-bit comparison of results.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/renderer.hpp"
#include "raster/vulkan_renderer.hpp"

namespace hab::test {

inline VulkanRendererOptions test_options() {
    VulkanRendererOptions o;
    o.context.validation = true;
    o.shadow_resolution = 256;
    return o;
}

inline void require_validation_clean(const VulkanRenderer& r) {
    const std::vector<std::string> messages = r.context().validation_messages();
    for (const std::string& m : messages) UNSCOPED_INFO(m);
    REQUIRE(r.context().validation_enabled());
    REQUIRE(messages.empty());
}

inline ShadeResult shade(Renderer& r, const Lattice& lattice, PixelSet set, uint32_t first, uint32_t end,
                         SampleStream stream = SampleStream::shared) {
    ShadeResult out;
    r.shade(lattice, ShadeRequest{first, end, std::move(set), stream}, out);
    return out;
}

inline bool same_bits(const ShadeResult& a, const ShadeResult& b) {
    return a.pixels == b.pixels && a.radiance.size() == b.radiance.size() &&
           std::memcmp(a.radiance.data(), b.radiance.data(), a.radiance.size() * sizeof(Rgb)) == 0 &&
           std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

}  // namespace hab::test

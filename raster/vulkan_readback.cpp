#include "raster/vulkan_readback.hpp"

#include <algorithm>
#include <cmath>

namespace hab {
namespace {

bool zero_nonfinite(Rgb& v) {
    bool found = false;
    for (int c = 0; c < kChannels; ++c) {
        if (!std::isfinite(v[c])) {
            v[c] = 0.0f;
            found = true;
        }
    }
    return found;
}

}  // namespace

uint64_t decode_shade(uint32_t first, uint32_t count, const float* data, const Target& target, bool reflected,
                      ShadeResult& out) {
    uint64_t nonfinite_samples = 0;
    const size_t target_pixels = target.readback_pixels();
    const uint32_t attachments = reflected ? 2 : 1;
    // Results are pixel-major, the readback pass-major: go through the pixels in blocks small
    // enough that a block's entries for every pass of the batch stay in cache.
    constexpr size_t kBlock = 64;
    for (size_t k0 = 0; k0 < out.pixels.size(); k0 += kBlock) {
        const size_t k1 = std::min(out.pixels.size(), k0 + kBlock);
        for (uint32_t b = 0; b < count; ++b) {
            const uint32_t i = first + b;
            const float* pass = data + static_cast<size_t>(b) * attachments * target_pixels * 4;
            for (size_t k = k0; k < k1; ++k) {
                const float* v = pass + static_cast<size_t>(target.index[k]) * 4;
                Rgb radiance{{v[0], v[1], v[2]}};
                float d = v[3];
                bool nonfinite = zero_nonfinite(radiance);
                if (!std::isfinite(d)) {
                    d = 0.0f;
                    nonfinite = true;
                }
                const size_t e = out.index(k, i);
                if (reflected) {
                    const float* r = v + target_pixels * 4;
                    Rgb value{{r[0], r[1], r[2]}};
                    nonfinite |= zero_nonfinite(value);
                    out.reflected[e] = value;
                }
                if (nonfinite) ++nonfinite_samples;
                out.radiance[e] = radiance;
                out.depth[e] = d;
            }
        }
    }
    return nonfinite_samples;
}

void decode_primary(uint32_t first, uint32_t count, const float* data, const Target& target, PrimaryResult& out) {
    const size_t target_pixels = target.readback_pixels();
    for (uint32_t b = 0; b < count; ++b) {
        const uint32_t i = first + b;
        const float* pass = data + static_cast<size_t>(b) * 3 * target_pixels * 4;
        for (size_t k = 0; k < out.pixels.size(); ++k) {
            const float* n = pass + static_cast<size_t>(target.index[k]) * 4;
            const float* a = n + target_pixels * 4;
            const float* e = a + target_pixels * 4;
            PrimarySample& s = out.hits[out.index(k, i)];
            s = PrimarySample{};
            s.object = static_cast<int32_t>(a[3]);
            if (s.object == kNoObject) continue;  // the clear value: nothing there
            s.depth = n[3];
            s.normal = {n[0], n[1], n[2]};
            s.albedo = Rgb{{a[0], a[1], a[2]}};
            s.emission = Rgb{{e[0], e[1], e[2]}};
        }
    }
}

}  // namespace hab

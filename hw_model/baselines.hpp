#pragma once
// The baselines of ALGORITHM.md §6, at equal samples per pixel.
#include <cstdint>

#include "hw_model/color.hpp"
#include "hw_model/image.hpp"
#include "hw_model/renderer.hpp"

namespace hab {

struct BaselineResult {
    Image image;  // W x H
    uint64_t shaded_samples = 0;
    uint64_t refined_pixels = 0;  // adaptive only: pixels that got the extra samples
    uint64_t primary_samples = 0;  // demodulated: pixels of primary passes (ALGORITHM.md §11)
    double spp() const {
        return static_cast<double>(shaded_samples) / (static_cast<double>(image.width) * image.height);
    }
};

// (a) The accumulation buffer: N passes over every pixel with the same t_i for all pixels.
BaselineResult render_accumulation_buffer(Renderer& renderer, int width, int height, uint32_t spp);

// (a') The accumulation buffer demodulated (ALGORITHM.md §10): N passes of D and primary_spp
// primary passes for ρ̄ and L̄e, L̂ = L̄e + ρ̄ · D̄ per pixel (the same primary passes as the
// demodulated hierarchy, so that its own gain can be told from the demodulation's).
// With emitter_edge_samples N_e > 0 (hab's extension, docs/design.md "Emitter edges"), the
// emitter-edge pixels' L̄e comes from N_e primary samples of their own.
BaselineResult render_accumulation_buffer_demodulated(Renderer& renderer, int width, int height, uint32_t spp,
                                                      uint32_t primary_spp, uint32_t emitter_edge_samples = 0);

// (a'') The accumulation buffer with emitter-edge samples (hab's extension, docs/design.md
// "Emitter edges"), not demodulated: primary_spp primary passes find the emitter-edge pixels,
// which output mean_N(Ls) - mean_N(Le) + mean_Ne(Le) from N_e primary samples of their own
// (unbiased); every other pixel is (a)'s. The control the hierarchy's emitter-edge samples are
// measured against: the same samples on the baseline.
BaselineResult render_accumulation_buffer_with_edges(Renderer& renderer, int width, int height, uint32_t spp,
                                                     uint32_t primary_spp, uint32_t emitter_edge_samples);

// (b) Independent per-pixel sampling: N samples of a decorrelated sequence per pixel. Also
// how masters are made (with many samples).
BaselineResult render_independent(Renderer& renderer, int width, int height, uint32_t spp);

// (c) Mitchell-style contrast-adaptive sampling: `initial` samples per pixel, then the pixels
// whose per-channel contrast C(min, max) exceeds T share the rest of the budget spp * W * H
// equally. initial = clamp(floor(spp / 2), 2, spp).
BaselineResult render_adaptive(Renderer& renderer, int width, int height, uint32_t spp,
                               const RgbT<double>& thresholds);

// The bytes the baselines allocate for a W x H image (checked against this machine's memory
// before anything is allocated: beyond it they throw std::invalid_argument).
uint64_t baseline_memory_bytes(int width, int height, bool adaptive);

}  // namespace hab

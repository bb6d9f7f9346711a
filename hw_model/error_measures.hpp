#pragma once
// The error measures of ALGORITHM.md §11, each against the same master: RMSE of linear
// radiance, display RMSE (of srgb(clamp(L, 0, 1))), relMSE, and RMSE without the emitters' own
// pixels. FLIP is the reference implementation's (cli/flip.hpp runs it).
#include <cstdint>
#include <vector>

#include "hw_model/image.hpp"

namespace hab {

// IEC 61966-2-1: the sRGB encoding of a linear value clamped to [0, 1] (NaN reads as 0).
double srgb_encoded(double linear);
// The display image: srgb_encoded per channel.
Image display_image(const Image& linear);

struct ErrorMeasures {
    double rmse = 0.0;
    double display_rmse = 0.0;
    double relmse = 0.0;  // mean over pixels and channels of (L - M)² / (M² + 0.01)
    double rmse_without_emitters = 0.0;
    uint64_t emitter_pixels = 0;  // pixels left out of rmse_without_emitters
};

// `emitters` marks the pixels whose primary hits are all emitters (W x H, row-major; empty:
// none). Throws std::invalid_argument when the sizes differ.
ErrorMeasures error_measures(const Image& image, const Image& master, const std::vector<uint8_t>& emitters);

}  // namespace hab

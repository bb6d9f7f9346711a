#pragma once
// Σ, min and max per channel over the samples of one pixel so far (ALGORITHM.md §4), added
// in sample-index order in the arithmetic type Real.
#include <algorithm>
#include <cstdint>

#include "hw_model/color.hpp"

namespace hab {

template <class Real>
struct SampleStatistics {
    uint32_t count = 0;
    RgbT<Real> sum{};
    RgbT<Real> min{};
    RgbT<Real> max{};
    // Samples that are 0 in every channel (an unlit light sample: occluded, or below the
    // horizon), for criterion 3's shared-zeros exemption (hab's extension, equations.hpp).
    uint32_t zeros = 0;

    void add(const Rgb& sample) {
        if (sample[0] == 0.0f && sample[1] == 0.0f && sample[2] == 0.0f) ++zeros;
        for (int c = 0; c < kChannels; ++c) {
            const Real v = static_cast<Real>(sample[c]);
            sum[c] += v;
            min[c] = count == 0 ? v : std::min(min[c], v);
            max[c] = count == 0 ? v : std::max(max[c], v);
        }
        ++count;
    }

    // (1/count) Σ, the mean of the samples so far.
    RgbT<Real> mean() const {
        RgbT<Real> m;
        for (int c = 0; c < kChannels; ++c) m[c] = sum[c] / static_cast<Real>(count);
        return m;
    }
};

}  // namespace hab

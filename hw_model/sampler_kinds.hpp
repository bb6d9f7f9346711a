#pragma once
// The concrete samplers behind make_sampler (sampler.hpp). Internal: include sampler.hpp and
// make_sampler instead; tests include this header for the kinds' limits.
#include "hw_model/sampler.hpp"

#include <cstdint>

namespace hab::detail {

// Counter-based pseudo-random numbers: t_i[k] of stream s is a hash of (seed, s, i, k).
class RandomSampler final : public Sampler {
public:
    RandomSampler(uint64_t seed, int dimensions);

protected:
    float compute(uint64_t index, int dimension, uint64_t stream) const override;
};

// Halton with random linear digit scrambling (Matoušek 1998): dimension k has the k-th prime
// base; the digit scrambles are hashed from (seed, stream, k, digit position).
class HaltonSampler final : public Sampler {
public:
    static constexpr int kMaxDimensions = 256;  // the size of the prime table

    // Throws std::invalid_argument beyond kMaxDimensions.
    HaltonSampler(uint64_t seed, int dimensions);

    static int base(int dimension);  // the prime of `dimension`, 0 <= dimension < kMaxDimensions

protected:
    float compute(uint64_t index, int dimension, uint64_t stream) const override;
};

// Owen-scrambled Sobol' with a shuffled index (Burley 2020, "Practical Hash-based Owen
// Scrambling"): 4 Sobol' dimensions, padded to any count by independent index shuffles per
// group of 4 dimensions.
class SobolSampler final : public Sampler {
public:
    static constexpr int kSobolDimensions = 4;
    static constexpr uint64_t kMaxIndex = uint64_t{1} << 32;  // indices must stay below

    SobolSampler(uint64_t seed, int dimensions);
    bool is_sobol_sequence() const override { return true; }

protected:
    // Throws std::out_of_range when index >= kMaxIndex.
    float compute(uint64_t index, int dimension, uint64_t stream) const override;
};

}  // namespace hab::detail

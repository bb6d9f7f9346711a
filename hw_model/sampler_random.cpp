#include "hw_model/sampler_kinds.hpp"

namespace hab::detail {

RandomSampler::RandomSampler(uint64_t seed, int dimensions)
    : Sampler(SamplerKind::random, seed, dimensions) {}

float RandomSampler::compute(uint64_t index, int dimension, uint64_t stream) const {
    uint64_t h = hash_combine(seed(), stream);
    h = hash_combine(h, index);
    h = hash_combine(h, static_cast<uint64_t>(dimension));
    // The top 24 bits, scaled by 2^-24: exactly representable in a float, at most 1 - 2^-24.
    return static_cast<float>(static_cast<uint32_t>(h >> 40)) * 0x1p-24f;
}

}  // namespace hab::detail

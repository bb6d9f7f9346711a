#include "hw_model/sampler.hpp"

#include "hw_model/sampler_kinds.hpp"

#include <stdexcept>
#include <string>

namespace hab {

std::string_view to_string(SamplerKind kind) {
    switch (kind) {
        case SamplerKind::random: return "random";
        case SamplerKind::halton: return "halton";
        case SamplerKind::sobol: return "sobol";
    }
    throw std::invalid_argument("unknown SamplerKind value " +
                                std::to_string(static_cast<int>(kind)));
}

SamplerKind parse_sampler_kind(std::string_view name) {
    for (SamplerKind kind : {SamplerKind::random, SamplerKind::halton, SamplerKind::sobol}) {
        if (name == to_string(kind)) return kind;
    }
    throw std::invalid_argument("unknown sampler '" + std::string(name) +
                                "' (known: random, halton, sobol)");
}

Sampler::Sampler(SamplerKind kind, uint64_t seed, int dimensions)
    : kind_(kind), seed_(seed), dimensions_(dimensions) {
    if (dimensions < 1) {
        throw std::invalid_argument("sampler dimensions must be at least 1, got " +
                                    std::to_string(dimensions));
    }
}

float Sampler::sample(uint64_t index, int dimension, uint64_t stream) const {
    if (dimension < 0 || dimension >= dimensions_) {
        throw std::out_of_range("sampler dimension " + std::to_string(dimension) +
                                " out of range: the " + std::string(to_string(kind_)) +
                                " sampler has " + std::to_string(dimensions_) + " dimensions");
    }
    return compute(index, dimension, stream);
}

std::unique_ptr<Sampler> make_sampler(SamplerKind kind, uint64_t seed, int dimensions) {
    if (dimensions < 1) {
        throw std::invalid_argument("sampler dimensions must be at least 1, got " +
                                    std::to_string(dimensions));
    }
    switch (kind) {
        case SamplerKind::random: return std::make_unique<detail::RandomSampler>(seed, dimensions);
        case SamplerKind::halton: return std::make_unique<detail::HaltonSampler>(seed, dimensions);
        case SamplerKind::sobol: return std::make_unique<detail::SobolSampler>(seed, dimensions);
    }
    throw std::invalid_argument("unknown SamplerKind value " +
                                std::to_string(static_cast<int>(kind)));
}

// The splitmix64 finaliser (Steele, Lea & Flood 2014, constants of Stafford's "Mix13"): a
// bijection of 64-bit words with full avalanche. Note mix64(0) == 0, which hash_combine avoids.
uint64_t mix64(uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

// Chains `value` into `seed`: mixing the value first (offset so that 0 does not hash to 0) and
// adding it to the seed plus the golden-ratio increment of splitmix64 before a final mix makes
// the result depend on both words and on their order.
uint64_t hash_combine(uint64_t seed, uint64_t value) {
    return mix64(seed + 0x9e3779b97f4a7c15ULL + mix64(value ^ 0xd1b54a32d192ed03ULL));
}

}  // namespace hab

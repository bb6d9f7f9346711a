#pragma once
// Incremental sample sequences t_0, t_1, … in [0,1)^d (ALGORITHM.md §2). Every prefix is a
// quadrature on its own; t_i[k] is computed on its own from (seed, stream, i, k), so nothing
// is allocated per dimension or per sample.
//
// `stream` selects a decorrelated copy of the sequence: stream 0 is the one shared sequence of
// the method of dependent tests; the per-pixel baselines use stream = 1 + padded pixel index.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace hab {

enum class SamplerKind { random, halton, sobol };

std::string_view to_string(SamplerKind kind);
// Throws std::invalid_argument naming the unknown name and the known ones.
SamplerKind parse_sampler_kind(std::string_view name);

class Sampler {
public:
    virtual ~Sampler() = default;

    SamplerKind kind() const { return kind_; }
    uint64_t seed() const { return seed_; }
    int dimensions() const { return dimensions_; }

    // Coordinate `dimension` of sample `index` of sequence `stream`, in [0, 1).
    // Throws std::out_of_range when dimension >= dimensions().
    float sample(uint64_t index, int dimension, uint64_t stream = 0) const;

    // Whether t_i[k] is sobol_coordinate of the stream's seed words (hw_model/sampler_sobol.hpp),
    // so that a device may compute the samples itself: the Sobol sampler, not one that wraps
    // or alters it (whatever kind() such a sampler reports).
    virtual bool is_sobol_sequence() const { return false; }

protected:
    Sampler(SamplerKind kind, uint64_t seed, int dimensions);
    virtual float compute(uint64_t index, int dimension, uint64_t stream) const = 0;

private:
    SamplerKind kind_;
    uint64_t seed_;
    int dimensions_;
};

// Throws std::invalid_argument when `dimensions` is below 1 or beyond what the kind supports.
std::unique_ptr<Sampler> make_sampler(SamplerKind kind, uint64_t seed, int dimensions);

// The stream of pixel (x, y)'s decorrelated sequence.
inline constexpr uint64_t pixel_stream(int32_t x, int32_t y) {
    return 1 + (static_cast<uint64_t>(static_cast<uint32_t>(y)) << 32) + static_cast<uint32_t>(x);
}

// 64-bit integer hashing shared by the samplers (a splitmix64-style finaliser).
uint64_t mix64(uint64_t x);
uint64_t hash_combine(uint64_t seed, uint64_t value);

}  // namespace hab

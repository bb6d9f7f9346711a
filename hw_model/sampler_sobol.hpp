#pragma once
// The Sobol sampler (SamplerKind::sobol) split into the part that depends on the stream and the
// part that depends on the sample index, so that a device can generate a pixel's samples itself:
// the host hashes each stream's seed words once (sobol_stream_seeds, 64-bit hashing), and
// t_i[k] is then 32-bit integer arithmetic on the index, one direction table and two of those
// words (sobol_coordinate; shaders/sobol.glsl computes the same bits on the device).
#include <array>
#include <cstdint>
#include <span>

namespace hab {

inline constexpr int kSobolBits = 32;
inline constexpr int kSobolDimensions = 4;  // Sobol' dimensions; more are groups of 4, shuffled apart

// Direction numbers: sobol_directions()[d][j] is v_(j+1) of Sobol' dimension d (the generator
// matrix column that index bit j, counted from the least significant, switches on).
using SobolDirections = std::array<std::array<uint32_t, kSobolBits>, kSobolDimensions>;
const SobolDirections& sobol_directions();

// Words per stream: one index-shuffle seed per group of 4 dimensions, then one scramble seed
// per dimension.
constexpr int sobol_seed_words(int dimensions) { return (dimensions + kSobolDimensions - 1) / kSobolDimensions + dimensions; }

// Writes the seed words of stream `stream` of the sampler of `seed` with `dimensions`
// dimensions into `words`. Throws std::invalid_argument unless words.size() is
// sobol_seed_words(dimensions).
void sobol_stream_seeds(uint64_t seed, uint64_t stream, int dimensions, std::span<uint32_t> words);

// Coordinate `dimension` of sample `index`, given its group's shuffle seed and its own scramble
// seed (words[dimension / 4] and words[groups + dimension] of sobol_stream_seeds).
float sobol_coordinate(uint32_t index, int dimension, uint32_t shuffle_seed, uint32_t scramble_seed);

}  // namespace hab

#include "hw_model/sampler_sobol.hpp"

#include "hw_model/sampler_kinds.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace hab {
namespace {

constexpr int kBits = kSobolBits;
constexpr int kDims = kSobolDimensions;
static_assert(kDims == detail::SobolSampler::kSobolDimensions);

// A primitive polynomial over GF(2) of degree s, its inner coefficients a (s-1 bits, the
// highest one first) and the initial direction numbers m_1 … m_s (Joe & Kuo).
struct SobolPolynomial {
    int s;
    uint32_t a;
    std::array<uint32_t, 3> m;
};

// Dimensions 1..3 (dimension 0 is the van der Corput sequence).
constexpr std::array<SobolPolynomial, kDims - 1> kPolynomials{{
    {1, 0, {1, 0, 0}},
    {2, 1, {1, 3, 0}},
    {3, 1, {1, 3, 1}},
}};

// Direction numbers v_1 … v_32 of each dimension, v_j = m_j 2^(32-j) (column j-1 of the
// generator matrix, most significant bit first), by the recurrence of Bratley & Fox:
// v_j = v_(j-s) ^ (v_(j-s) >> s) ^ XOR_(k=1..s-1) a_k v_(j-k).
constexpr std::array<std::array<uint32_t, kBits>, kDims> make_directions() {
    std::array<std::array<uint32_t, kBits>, kDims> v{};
    for (int j = 0; j < kBits; ++j) v[0][j] = uint32_t{1} << (kBits - 1 - j);
    for (int d = 1; d < kDims; ++d) {
        const SobolPolynomial& p = kPolynomials[d - 1];
        for (int j = 0; j < p.s; ++j) v[d][j] = p.m[j] << (kBits - 1 - j);
        for (int j = p.s; j < kBits; ++j) {
            uint32_t x = v[d][j - p.s] ^ (v[d][j - p.s] >> p.s);
            for (int k = 1; k < p.s; ++k) {
                if ((p.a >> (p.s - 1 - k)) & 1u) x ^= v[d][j - k];
            }
            v[d][j] = x;
        }
    }
    return v;
}

constexpr std::array<std::array<uint32_t, kBits>, kDims> kDirections = make_directions();
// m_j of the second dimension: 1, 3, 5, 15, 17, 51 (Joe & Kuo's table; Sobol' 1967).
static_assert(kDirections[1][2] == 5u << 29 && kDirections[1][3] == 15u << 28 &&
              kDirections[1][5] == 51u << 26);

// The product of a generator matrix with an index's bits is the XOR of the direction numbers
// of its set bits; it is tabulated per byte of the index: kByteTables[d][k][v] is the XOR of
// the direction numbers of the set bits of v << 8k.
using ByteTables = std::array<std::array<std::array<uint32_t, 256>, kBits / 8>, kDims>;

constexpr ByteTables make_byte_tables() {
    ByteTables t{};
    for (int d = 0; d < kDims; ++d) {
        for (int k = 0; k < kBits / 8; ++k) {
            for (uint32_t v = 0; v < 256; ++v) {
                uint32_t x = 0;
                for (int bit = 0; bit < 8; ++bit) {
                    if ((v >> bit) & 1u) x ^= kDirections[d][static_cast<size_t>(8 * k + bit)];
                }
                t[d][k][v] = x;
            }
        }
    }
    return t;
}

constexpr ByteTables kByteTables = make_byte_tables();

uint32_t sobol(uint32_t index, int dimension) {
    const auto& t = kByteTables[static_cast<size_t>(dimension)];
    return t[0][index & 0xffu] ^ t[1][(index >> 8) & 0xffu] ^ t[2][(index >> 16) & 0xffu] ^
           t[3][index >> 24];
}

constexpr uint32_t reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
    x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
    return (x >> 16) | (x << 16);
}
static_assert(reverse_bits(1u) == 0x80000000u && reverse_bits(0x80000001u) == 0x80000001u &&
              reverse_bits(0x12345678u) == 0x1e6a2c48u);

// laine_karras_permutation: between bit reversals, bit j from the top is flipped depending only
// on the bits above it (shared with the shader, which must compute the same bits).
#include "shaders/laine_karras.h"

constexpr uint32_t nested_uniform_scramble(uint32_t x, uint32_t seed) {
    return reverse_bits(laine_karras_permutation(reverse_bits(x), seed));
}

// Domain tags keep the index-shuffle seeds and the coordinate seeds apart: their top 16 bits
// differ, and the group or dimension XORed in stays below 2^31.
constexpr uint64_t kShuffleTag = 0x73687566666c6531ULL;  // "shuffle1"
constexpr uint64_t kScrambleTag = 0x736372616d626c65ULL;  // "scramble"

uint32_t seed32(uint64_t h) { return static_cast<uint32_t>(h >> 32); }

uint32_t shuffle_seed(uint64_t stream_hash, int group) {
    return seed32(hash_combine(stream_hash, kShuffleTag ^ static_cast<uint64_t>(group)));
}

uint32_t scramble_seed(uint64_t stream_hash, int dimension) {
    return seed32(hash_combine(stream_hash, kScrambleTag ^ static_cast<uint64_t>(dimension)));
}

}  // namespace

const SobolDirections& sobol_directions() { return kDirections; }

void sobol_stream_seeds(uint64_t seed, uint64_t stream, int dimensions, std::span<uint32_t> words) {
    if (dimensions < 1 || words.size() != static_cast<size_t>(sobol_seed_words(dimensions))) {
        throw std::invalid_argument("sobol_stream_seeds: " + std::to_string(words.size()) + " words for " +
                                    std::to_string(dimensions) + " dimensions, expected " +
                                    std::to_string(sobol_seed_words(dimensions)));
    }
    const uint64_t stream_hash = hash_combine(seed, stream);
    const int groups = sobol_seed_words(dimensions) - dimensions;
    for (int g = 0; g < groups; ++g) words[static_cast<size_t>(g)] = shuffle_seed(stream_hash, g);
    for (int d = 0; d < dimensions; ++d) words[static_cast<size_t>(groups + d)] = scramble_seed(stream_hash, d);
}

float sobol_coordinate(uint32_t index, int dimension, uint32_t shuffle_seed, uint32_t scramble_seed) {
    // The index, Owen scrambled as a 32-bit word, most significant bit first, with a seed of
    // its dimension group: each bit of the result depends on that bit and the more significant
    // ones only, so each aligned block [j 2^m, (j+1) 2^m) of indices maps onto an aligned
    // block, itself a (0, m, 2)-net in Sobol' dimensions 0 and 1; the groups' blocks are
    // paired at random. (Index bits 24 and up only reach the coordinates' bits below 2^-24,
    // which the float drops: in float, the sequence has 2^24 distinct points per group.)
    const uint32_t shuffled = nested_uniform_scramble(index, shuffle_seed);

    // The coordinate, Owen scrambled with a seed of its own dimension.
    const uint32_t x = nested_uniform_scramble(sobol(shuffled, dimension % kDims), scramble_seed);

    // The top 24 bits, scaled by 2^-24: exactly representable, at most 1 - 2^-24.
    return static_cast<float>(x >> 8) * 0x1p-24f;
}

namespace detail {

SobolSampler::SobolSampler(uint64_t seed, int dimensions)
    : Sampler(SamplerKind::sobol, seed, dimensions) {}

float SobolSampler::compute(uint64_t index, int dimension, uint64_t stream) const {
    if (index >= kMaxIndex) {
        throw std::out_of_range("sobol sampler: sample index " + std::to_string(index) +
                                " out of range, indices must be below 2^32");
    }
    const uint64_t stream_hash = hash_combine(seed(), stream);
    return sobol_coordinate(static_cast<uint32_t>(index), dimension, shuffle_seed(stream_hash, dimension / kDims),
                            scramble_seed(stream_hash, dimension));
}

}  // namespace detail
}  // namespace hab

// The Sobol sampler's t_i[k] on the device (HAB_FLAG_DEVICE_SOBOL), bit for bit the host's
// sobol_coordinate (hw_model/sampler_sobol.cpp): the host hashes each pixel's stream into its
// seed words once per request (sobol_stream_seeds), the shader does the 32-bit part per sample.
// GLSL's uint arithmetic wraps modulo 2^32 as C++'s uint32_t does.
#ifndef HAB_SOBOL_GLSL
#define HAB_SOBOL_GLSL

#include "laine_karras.h"

// Nested uniform (Owen) scramble: the hash between bit reversals.
uint nested_uniform_scramble(uint x, uint seed) {
    return bitfieldReverse(laine_karras_permutation(bitfieldReverse(x), seed));
}

// The generator matrix of Sobol' dimension d times the index's bits, a nibble at a time (the
// host's byte tables, smaller: 8 lookups and no loop that runs as long as its slowest lane).
uint sobol_bits(uint index, int d) {
    uint x = 0u;
    for (int n = 0; n < 8; ++n) x ^= sobol_nibble(16 * n + int((index >> (4 * n)) & 15u), d);
    return x;
}

// t_i[k] from the group's shuffle seed and the dimension's scramble seed: the top 24 bits,
// scaled by 2^-24 (exact in float).
float sobol_coordinate(uint index, int k, uint shuffle_seed, uint scramble_seed) {
    uint shuffled = nested_uniform_scramble(index, shuffle_seed);
    uint x = nested_uniform_scramble(sobol_bits(shuffled, k % 4), scramble_seed);
    return float(x >> 8) * (1.0 / 16777216.0);
}

#endif

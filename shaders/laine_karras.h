// Burley's Laine-Karras style hash (Burley 2020, "Practical Hash-based Owen Scrambling"), the
// one definition for the host's Sobol sampler (hw_model/sampler_sobol.cpp) and the shader that
// computes the same samples (shaders/sobol.glsl): each output bit depends only on the input
// bits at or below it, so, applied between bit reversals, it is a nested uniform (Owen)
// scramble. C++'s uint32_t and GLSL's uint both wrap modulo 2^32.
#ifndef HAB_LAINE_KARRAS_H
#define HAB_LAINE_KARRAS_H

#ifdef __cplusplus
#define HAB_UINT32 uint32_t
#define HAB_CONSTEXPR constexpr
#else
#define HAB_UINT32 uint
#define HAB_CONSTEXPR
#endif

HAB_CONSTEXPR HAB_UINT32 laine_karras_permutation(HAB_UINT32 x, HAB_UINT32 seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

#undef HAB_UINT32
#undef HAB_CONSTEXPR
#endif

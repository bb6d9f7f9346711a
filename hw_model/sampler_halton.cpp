#include "hw_model/sampler_kinds.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hab::detail {
namespace {

constexpr int kPrimes = HaltonSampler::kMaxDimensions;

// The first kPrimes primes (2, 3, 5, …, 1619), by trial division at compile time.
constexpr std::array<uint32_t, kPrimes> make_primes() {
    std::array<uint32_t, kPrimes> primes{};
    int count = 0;
    for (uint32_t candidate = 2; count < kPrimes; ++candidate) {
        bool prime = true;
        for (int i = 0; i < count && primes[i] * primes[i] <= candidate; ++i) {
            if (candidate % primes[i] == 0) {
                prime = false;
                break;
            }
        }
        if (prime) primes[count++] = candidate;
    }
    return primes;
}

// Digits scrambled at least, per base: the fewest D with b^-D < 2^-24, so that the
// unscrambled tail below digit D is finer than a float's resolution on [0, 1).
constexpr std::array<int, kPrimes> make_min_digits(const std::array<uint32_t, kPrimes>& primes) {
    std::array<int, kPrimes> digits{};
    for (int i = 0; i < kPrimes; ++i) {
        uint64_t power = 1;
        int d = 0;
        while (power <= (uint64_t{1} << 24)) {
            power *= primes[i];
            ++d;
        }
        digits[i] = d;
    }
    return digits;
}

constexpr std::array<uint32_t, kPrimes> kPrimeTable = make_primes();
constexpr std::array<int, kPrimes> kMinDigits = make_min_digits(kPrimeTable);
static_assert(kPrimeTable[0] == 2 && kPrimeTable[1] == 3 && kPrimeTable[63] == 311 &&
              kPrimeTable[kPrimes - 1] == 1619);
static_assert(kMinDigits[0] == 25 && kMinDigits[1] == 16);

}  // namespace

HaltonSampler::HaltonSampler(uint64_t seed, int dimensions)
    : Sampler(SamplerKind::halton, seed, dimensions) {
    if (dimensions > kMaxDimensions) {
        throw std::invalid_argument("halton sampler: " + std::to_string(dimensions) +
                                    " dimensions requested, at most " +
                                    std::to_string(kMaxDimensions) +
                                    " are supported (one prime base per dimension)");
    }
}

int HaltonSampler::base(int dimension) {
    return static_cast<int>(kPrimeTable.at(static_cast<size_t>(dimension)));
}

float HaltonSampler::compute(uint64_t index, int dimension, uint64_t stream) const {
    const uint64_t b = kPrimeTable[static_cast<size_t>(dimension)];
    const int min_digits = kMinDigits[static_cast<size_t>(dimension)];
    const uint64_t dimension_hash =
        hash_combine(hash_combine(seed(), stream), static_cast<uint64_t>(dimension));

    // Radical inverse with digit j (the coefficient of b^-(j+1)) mapped to (a_j d + c_j) mod b,
    // a_j in [1, b-1] and c_j in [0, b-1] hashed from (seed, stream, dimension, j). As b is
    // prime, every such map permutes the digits, so the stratification of the Halton sequence
    // (b^m consecutive indices fill the b^m intervals of width b^-m once each) survives.
    // Digits past the index's own are zeros and are scrambled too (to c_j), down to b^-D <
    // 2^-24; more digits follow while the index has any.
    const double inv_b = 1.0 / static_cast<double>(b);
    double scale = inv_b;
    double x = 0.0;
    uint64_t rest = index;
    for (int j = 0; j < min_digits || rest != 0; ++j) {
        uint64_t digit;
        if (rest <= 0xffffffffULL) {  // 32-bit division where it suffices: it is faster
            const auto r = static_cast<uint32_t>(rest);
            const auto b32 = static_cast<uint32_t>(b);
            digit = r % b32;
            rest = r / b32;
        } else {
            digit = rest % b;
            rest /= b;
        }
        // One splitmix64 step per digit: distinct j give distinct inputs to the bijection mix64.
        const uint64_t h =
            mix64(dimension_hash + 0x9e3779b97f4a7c15ULL * static_cast<uint64_t>(j + 1));
        // 32-bit halves scaled to [0, b-1) and [0, b) by a multiply-shift (bias below b/2^32).
        const uint64_t a = 1 + (((h & 0xffffffffULL) * (b - 1)) >> 32);
        const uint64_t c = ((h >> 32) * b) >> 32;
        x += static_cast<double>((a * digit + c) % b) * scale;
        scale *= inv_b;
    }
    // x < 1 as a real number, but the nearest float (or already the nearest double, for long
    // indices) may be 1.0: this is float rounding of a value within 2^-25 of 1, not clamping
    // of a value out of range, so the largest float below 1 is its correct stand-in.
    float result = static_cast<float>(x);
    if (result >= 1.0f) result = std::nextafter(1.0f, 0.0f);
    return result;
}

}  // namespace hab::detail

// The pyramid's word formats at huge sample counts (N_0 of 10^5 and more): samples are added
// into one pyramid word through the controller's own path (PyramidStore::accumulate, which the
// SampleAccumulator calls per fragment: the sample is quantized to the format, added, and the
// sum quantized again) and compared with an fp64 sum of the same float samples.
//
// Where a floating-point sum stops accumulating is derived, not assumed: with p significand
// bits (the leading one included: fp32 24, fp16 11, bfloat16 8) a sum S has
// ulp(S) = 2^(floor(log2 S) - p + 1), and adding v > 0 leaves S unchanged once v < ulp(S)/2 (or
// v = ulp(S)/2 and S even). For a constant sample v the sum grows (exactly, or rounding up) until
// it reaches S* = 2^(p + ceil(log2 v)), and stays there: for v = 2^k after exactly 2^p samples.
// Fixed point adds exactly on its grid and saturates at 2^i - 2^-f (it does not wrap).
//
// `test_word_format_extremes "[report]"` prints the table of docs/results.md.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "hw_model/controller/config.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/word_format.hpp"
#include "hw_model/lattice.hpp"

using namespace hab;
using namespace hab::ctl;

namespace {

// Counter-based uniform [0, 1) (splitmix64): the same stream on every platform.
double uniform(uint64_t i, uint64_t seed) {
    uint64_t z = i * 0x9e3779b97f4a7c15ULL + seed * 0xbf58476d1ce4e5b9ULL + 0x632be59bd9b14e17ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// The radiance streams of the study: a sample per index, in float (as fragments carry it).
struct Stream {
    const char* name;
    std::function<float(uint64_t)> sample;
};
constexpr double kHdrMax = 64.0;  // the HDR stream's declared L_max
const std::vector<Stream>& streams() {
    static const std::vector<Stream> s = {
        {"constant 0.5", [](uint64_t) { return 0.5f; }},
        {"uniform [0,1)", [](uint64_t i) { return static_cast<float>(uniform(i, 1)); }},
        // heavy-tailed: L_max u^4, mean L_max / 5 (a light source's edge in a pixel)
        {"HDR 64 u^4", [](uint64_t i) { return static_cast<float>(kHdrMax * std::pow(uniform(i, 2), 4.0)); }},
        {"dim 0.01 u", [](uint64_t i) { return static_cast<float>(0.01 * uniform(i, 3)); }},
    };
    return s;
}

struct Accumulated {
    double word = 0;           // the word's sum after n samples
    double exact = 0;          // fp64 sum of the same float samples
    double exact_squares = 0;  // fp64 sum of their squares (for the Monte Carlo error)
    uint64_t saturations = 0;  // words the store reported saturated
    uint64_t stalled_at = 0;   // the first sample whose add left a positive sum unchanged (0: none)
    double stall_sum = 0;      // the sum at that moment
};

// Adds n samples into one pyramid word (red channel; green and blue stay 0) of `format`.
Accumulated accumulate(const WordFormat& format, uint64_t n, const std::function<float(uint64_t)>& sample) {
    const Lattice lattice(1, 1, 0);
    PyramidStore store(lattice, format, {static_cast<uint32_t>(n)}, 1);
    const Pixel p{0, 0};
    Accumulated out;
    for (uint64_t i = 0; i < n; ++i) {
        const float v = sample(i);
        const double before = store.running(p).sum[0];
        out.saturations += store.accumulate(p, Rgb{{v, 0.0f, 0.0f}}, 0.5f);
        out.exact += static_cast<double>(v);
        out.exact_squares += static_cast<double>(v) * static_cast<double>(v);
        const double after = store.running(p).sum[0];
        if (out.stalled_at == 0 && v > 0.0f && after == before && before > 0.0) {
            out.stalled_at = i + 1;
            out.stall_sum = after;
        }
    }
    out.word = store.running(p).sum[0];
    return out;
}

double relative_error(const Accumulated& a) { return std::abs(a.word - a.exact) / a.exact; }

// The Monte Carlo error of the mean of the same samples, relative: sigma / (sqrt(n) mean).
double relative_noise(const Accumulated& a, uint64_t n) {
    const double mean = a.exact / static_cast<double>(n);
    const double variance = std::max(a.exact_squares / static_cast<double>(n) - mean * mean, 0.0);
    return std::sqrt(variance / static_cast<double>(n)) / mean;
}

// The significand bits of the floating-point formats, from their definitions (IEEE 754
// binary32 and binary16, and bfloat16: binary32's upper half).
int significand_bits(const WordFormat& f) {
    switch (f.kind) {
        case WordKind::fp32: return 24;
        case WordKind::fp16: return 11;
        case WordKind::bf16: return 8;
        case WordKind::fixed: break;
    }
    return 0;
}

// S* = 2^(p + ceil(log2 v)) of the header comment, for the sample as the format stores it.
double predicted_stall_sum(const WordFormat& f, float v) {
    bool ignored = false;
    const double q = f.quantize(static_cast<double>(v), ignored);
    return std::ldexp(1.0, significand_bits(f) + static_cast<int>(std::ceil(std::log2(q))));
}

const std::vector<WordFormat>& report_formats() {
    static const std::vector<WordFormat> f = {WordFormat::fp32(),         WordFormat::fp16(),         WordFormat::bf16(),
                                              WordFormat::fixed(23, 1),   WordFormat::fixed(20, 4),   WordFormat::fixed(16, 8),
                                              WordFormat::fixed(12, 12)};
    return f;
}

}  // namespace

TEST_CASE("a constant sample stalls each float format's sum where its significand width says", "[word][extremes]") {
    for (const WordFormat& f : {WordFormat::fp16(), WordFormat::bf16(), WordFormat::fp32()}) {
        const int p = significand_bits(f);
        // Powers of two (exact until the stall, which comes after exactly 2^p samples) and
        // values between them (the sum rounds up on the way and stalls at the next power).
        for (float v : {0.5f, 1.0f, 0.25f, 0.75f, 0.3f, 3.0f}) {
            if (f.kind == WordKind::fp32 && v != 0.5f && v != 0.75f) continue;  // 2^24 adds each: two are enough
            const uint64_t cap = (uint64_t{1} << (p + 1)) + 16;
            const Accumulated a = accumulate(f, cap, [v](uint64_t) { return v; });
            INFO(f.name() << " v = " << v);
            REQUIRE(a.stalled_at > 0);
            CHECK(a.stall_sum == predicted_stall_sum(f, v));
            CHECK(a.word == a.stall_sum);  // and stays there: no later add moves it
            CHECK(a.saturations == 0);     // stalled, not saturated
            if (v == 0.5f || v == 1.0f || v == 0.25f) {
                CHECK(a.stalled_at == (uint64_t{1} << p) + 1);  // 2^p samples count, the next is lost
            }
        }
    }
    // The classic figures, as a cross-check of the formula: fp16 counts ones to 2048, bfloat16 to 256.
    CHECK(accumulate(WordFormat::fp16(), 5000, [](uint64_t) { return 1.0f; }).word == 2048.0);
    CHECK(accumulate(WordFormat::bf16(), 5000, [](uint64_t) { return 1.0f; }).word == 256.0);
}

TEST_CASE("fp16 and bfloat16 stop accumulating uniform radiance far below N_0 = 1e5", "[word][extremes]") {
    const auto& uniform01 = streams()[1].sample;
    // Samples < 1: once ulp(S)/2 >= 1, i.e. S >= 2^p, nothing is added any more.
    const Accumulated half = accumulate(WordFormat::fp16(), 100000, uniform01);
    CHECK(half.word == 2048.0);
    CHECK(half.exact > 49000.0);
    CHECK(relative_error(half) > 0.95);
    const Accumulated bf = accumulate(WordFormat::bf16(), 100000, uniform01);
    CHECK(bf.word == 256.0);
    CHECK(relative_error(bf) > 0.99);
    // Below the stall (ulp(S) <= 1, S < 2048) rounding to nearest is unbiased: 3000 samples
    // (sum ~1500) stay within a few percent.
    const Accumulated early = accumulate(WordFormat::fp16(), 3000, uniform01);
    CHECK(relative_error(early) < 0.03);
}

TEST_CASE("fp16 saturates at 65504 on HDR sums, counts it and never becomes infinite", "[word][extremes]") {
    const Accumulated a = accumulate(WordFormat::fp16(), 100000, streams()[2].sample);
    CHECK(a.word == 65504.0);
    CHECK(a.saturations > 0);
    CHECK(std::isfinite(a.word));
    CHECK(a.exact > 1.2e6);
}

TEST_CASE("fixed point adds exactly on its grid and saturates at 2^i - 2^-f instead of wrapping", "[word][extremes]") {
    SECTION("below its range: the sum is the exact sum of the quantized samples") {
        const WordFormat f = WordFormat::fixed(20, 4);
        const auto& s = streams()[1].sample;
        const Accumulated a = accumulate(f, 1000000, s);
        double quantized = 0;
        for (uint64_t i = 0; i < 1000000; ++i) {
            bool ignored = false;
            quantized += f.quantize(static_cast<double>(s(i)), ignored);
        }
        CHECK(a.word == quantized);
        CHECK(a.saturations == 0);
        // each sample's rounding is at most half a step; unbiased rounding keeps the sum far
        // closer (~ sqrt(N) steps)
        CHECK(std::abs(a.word - a.exact) <= 1000000 * std::ldexp(1.0, -5));
        CHECK(relative_error(a) < 1e-4);
    }
    SECTION("beyond it: pinned at the largest value, counted, never negative") {
        for (const WordFormat& f : {WordFormat::fixed(12, 12), WordFormat::fixed(16, 8), WordFormat::fixed(8, 1)}) {
            INFO(f.name());
            const double max = f.max_value();
            CHECK(max == std::ldexp(1.0, f.integer_bits) - std::ldexp(1.0, -f.fraction_bits));
            const uint64_t n = static_cast<uint64_t>(std::ceil(2.0 * max / 0.5)) + 10;  // twice the range of 0.5s
            const Accumulated a = accumulate(f, n, [](uint64_t) { return 0.5f; });
            CHECK(a.word == max);
            CHECK(a.word > 0);
            // every add after the sum first exceeded max saturates
            const uint64_t fitting = static_cast<uint64_t>(std::floor(max / 0.5));
            CHECK(a.saturations == n - fitting);
        }
    }
    SECTION("the 24-bit fixed point cannot hold N_0 = 1e5 HDR samples at all") {
        const Accumulated a = accumulate(WordFormat::fixed(20, 4), 100000, streams()[2].sample);
        CHECK(a.word == WordFormat::fixed(20, 4).max_value());  // 2^20 < 1.28e6
        CHECK(a.saturations > 0);
    }
}

TEST_CASE("the default word format adds far less error than Monte Carlo noise up to N_0 = 1e6", "[word][extremes]") {
    const ControllerConfig config = load_config(std::string(HAB_SOURCE_DIR) + "/hw_model/controller/default_config.json");
    INFO("default word format: " << config.word_format.name());
    for (const Stream& s : streams()) {
        for (uint64_t n : {uint64_t{100000}, uint64_t{1000000}}) {
            const Accumulated a = accumulate(config.word_format, n, s.sample);
            INFO(s.name << " N = " << n << ": word " << a.word << " exact " << a.exact << " noise "
                        << relative_noise(a, n));
            CHECK(a.saturations == 0);
            CHECK(relative_error(a) < (n == 100000 ? 1e-4 : 1e-3));
            // at 1e5 below a tenth of the noise of the mean, at 1e6 still below it
            CHECK(relative_error(a) <= (n == 100000 ? 0.1 : 1.0) * relative_noise(a, n));
        }
    }
}

TEST_CASE("fp32 sums lose the samples below half an ulp: biased low from about N_0 = 1e6 on", "[word][extremes]") {
    // The limit of the default: a sample v < ulp(S)/2 adds nothing, and one just above it adds
    // a whole ulp, so a skewed stream (most samples small, a few large) is summed low. At
    // 1e6 HDR samples the bias is above 1e-4 (about half the noise of the mean), at 1e7 it is
    // one percent, 25 times the noise: fp32 is no format for a running sum of 1e7 samples.
    const auto& hdr = streams()[2].sample;
    const Accumulated a6 = accumulate(WordFormat::fp32(), 1000000, hdr);
    CHECK(a6.word < a6.exact);
    CHECK(relative_error(a6) > 1e-4);
    const Accumulated a7 = accumulate(WordFormat::fp32(), 10000000, hdr);
    CHECK(a7.word < a7.exact);
    CHECK(relative_error(a7) > 5e-3);
    CHECK(relative_error(a7) > 10 * relative_noise(a7, 10000000));
}

TEST_CASE("word format error table at huge sample counts", "[.][report]") {
    std::printf("| format | stream | N | word sum | fp64 sum | relative error | MC noise of the mean | saturated adds | first sample lost |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (const WordFormat& f : report_formats()) {
        for (const Stream& s : streams()) {
            for (uint64_t n : {uint64_t{100000}, uint64_t{1000000}, uint64_t{10000000}}) {
                const Accumulated a = accumulate(f, n, s.sample);
                std::printf("| %s | %s | %.0e | %.7g | %.7g | %.2e | %.2e | %llu | %s |\n", f.name().c_str(), s.name,
                            static_cast<double>(n), a.word, a.exact, relative_error(a), relative_noise(a, n),
                            static_cast<unsigned long long>(a.saturations),
                            a.stalled_at ? std::to_string(a.stalled_at).c_str() : "-");
            }
        }
    }
}

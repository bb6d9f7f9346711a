// The refiner's arithmetic in the word format (hw_model/controller/word_arithmetic.hpp): every
// result of the equations rounded to the format, not only the stored words.
#include <catch2/catch.hpp>

#include <cstdint>

#include "hw_model/controller/word_arithmetic.hpp"
#include "hw_model/equations.hpp"

using namespace hab;
using namespace hab::ctl;

namespace {

struct Words {
    uint64_t saturations = 0;
    WordArithmetic arithmetic;
    explicit Words(const WordFormat& format) : arithmetic{format, &saturations} {}
    WordReal operator()(float v) { return {arithmetic.round(v), &arithmetic}; }
    RgbT<WordReal> rgb(float v) { return RgbT<WordReal>::splat((*this)(v)); }
};

}  // namespace

TEST_CASE("word arithmetic rounds every result to the format, not only the final one", "[word]") {
    Words fp16(WordFormat::fp16());
    // fp16 has 11 significant bits: 2048 + 1 is halfway between 2048 and 2050 and rounds to even.
    CHECK((fp16(2048) + fp16(1)).value() == 2048.0f);
    // The mean of four neighbours summed in fp16, one add at a time: 2048, 2048, 2048, 2048, / 4.
    const RgbT<WordReal> values[4] = {fp16.rgb(2048), fp16.rgb(1), fp16.rgb(1), fp16.rgb(1)};
    const RgbT<WordReal> mean = equations::neighbour_mean(values, 4);
    CHECK(mean[0].value() == 512.0f);
    // The same mean in float, rounded only when stored, is 2051 / 4 = 512.75 -> 513 (ties to even
    // on fp16's 0.5 grid at 512): the two differ, so the format reaches the equations.
    const Rgb float_values[4] = {Rgb::splat(2048), Rgb::splat(1), Rgb::splat(1), Rgb::splat(1)};
    bool saturated = false;
    CHECK(WordFormat::fp16().quantize(equations::neighbour_mean(float_values, 4)[0], saturated) == 513.0f);
    CHECK(fp16.saturations == 0);
}

TEST_CASE("word arithmetic: constants and counts are exact operands, results are words", "[word]") {
    Words bf16(WordFormat::bf16());
    // 3 / 7 in bfloat16 (8 significant bits, 2^-9 apart in [1/4, 1/2)): 0.428571... -> 219/512.
    const WordReal third = bf16(3) / WordReal(7);
    CHECK(third.value() == 219.0f / 512.0f);
    // A sample count as divisor: the estimate Σ / N of an fp32-exact sum, rounded once.
    SampleStatistics<WordReal> e;
    e.count = 3;
    e.sum = bf16.rgb(1.0f);
    CHECK(equations::estimate_value(e)[1].value() == bf16.arithmetic.round(1.0 / 3.0));
    // The contrast C(a, b) = |a - b| / (a + b) with each step in the format.
    const WordReal c = equations::contrast(bf16(0.25f), bf16(1.0f));
    CHECK(c.value() == bf16.arithmetic.round(0.75 / 1.25));
    CHECK(equations::contrast(bf16(0), bf16(0)).value() == 0.0f);
}

TEST_CASE("word arithmetic: a result beyond the fixed-point range saturates and is counted", "[word]") {
    Words fixed(WordFormat::fixed(2, 4));  // largest value 4 - 1/16
    const WordReal big = fixed(3.0f) + fixed(2.0f);
    CHECK(big.value() == 3.9375f);
    CHECK(fixed.saturations == 1);
    const WordReal negative = fixed(0.5f) - fixed(1.0f);  // signed: -0.5 is a word
    CHECK(negative.value() == -0.5f);
    CHECK(abs(negative).value() == 0.5f);
    // A candidate below zero makes a contrast beyond 1: in the format it saturates too.
    const WordReal contrast = equations::contrast(fixed(-0.5f), fixed(0.75f));  // 1.25 / 0.25 = 5
    CHECK(contrast.value() == 3.9375f);
    CHECK(fixed.saturations == 2);
}

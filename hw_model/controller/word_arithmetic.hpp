#pragma once
// Arithmetic in the pyramid's word format. A WordReal is a value of the format (held in float:
// every format is a subset of float) whose every +, -, * and / result is rounded to the format
// (WordFormat::quantize of the result computed in double: nearest, ties to even; beyond the
// largest magnitude it saturates, counted). The refiner instantiates the equations
// (hw_model/equations.hpp) with it for fp16, bfloat16 and fixed-point words, so that its
// predictor, corrector, candidate and contrasts are computed in the format, as a datapath of
// that width would; with fp32 words it computes in float, which is the same arithmetic.
#include <cmath>
#include <cstdint>

#include "hw_model/controller/word_format.hpp"

namespace hab::ctl {

// The format results are rounded to, and the counter of the results that saturated.
struct WordArithmetic {
    WordFormat format;
    uint64_t* saturations = nullptr;

    float round(double v) const {
        bool saturated = false;
        const float out = format.quantize(v, saturated);
        if (saturated) ++*saturations;
        return out;
    }
};

class WordReal {
public:
    constexpr WordReal() = default;
    // An exact operand (a constant, a sample count, a neighbour count: a divider by k is a
    // shift or a small-integer divide); results of operations on it are rounded.
    constexpr WordReal(float v) : value_(v) {}  // NOLINT: implicit, as the equations' literals need
    constexpr WordReal(int v) : value_(static_cast<float>(v)) {}            // NOLINT: k, 0
    constexpr WordReal(uint32_t v) : value_(static_cast<float>(v)) {}       // NOLINT: N_l (at most 2^24 here)
    // A value already in the format, rounding what is computed from it with `arithmetic`.
    constexpr WordReal(float v, const WordArithmetic* arithmetic) : value_(v), arithmetic_(arithmetic) {}

    constexpr float value() const { return value_; }
    explicit constexpr operator float() const { return value_; }

    friend WordReal operator+(WordReal a, WordReal b) { return result(a, b, double{a.value_} + double{b.value_}); }
    friend WordReal operator-(WordReal a, WordReal b) { return result(a, b, double{a.value_} - double{b.value_}); }
    friend WordReal operator*(WordReal a, WordReal b) { return result(a, b, double{a.value_} * double{b.value_}); }
    friend WordReal operator/(WordReal a, WordReal b) { return result(a, b, double{a.value_} / double{b.value_}); }
    WordReal& operator+=(WordReal b) { return *this = *this + b; }
    // |a| is in the format whenever a is (every format here is sign-magnitude symmetric).
    friend WordReal abs(WordReal a) { return {std::abs(a.value_), a.arithmetic_}; }

    friend bool operator<(WordReal a, WordReal b) { return a.value_ < b.value_; }
    friend bool operator>(WordReal a, WordReal b) { return a.value_ > b.value_; }
    friend bool operator<=(WordReal a, WordReal b) { return a.value_ <= b.value_; }
    friend bool operator>=(WordReal a, WordReal b) { return a.value_ >= b.value_; }
    friend bool operator==(WordReal a, WordReal b) { return a.value_ == b.value_; }

private:
    static WordReal result(WordReal a, WordReal b, double exact) {
        const WordArithmetic* arithmetic = a.arithmetic_ != nullptr ? a.arithmetic_ : b.arithmetic_;
        if (arithmetic == nullptr) return {static_cast<float>(exact)};  // constants only
        return {arithmetic->round(exact), arithmetic};
    }

    float value_ = 0.0f;
    const WordArithmetic* arithmetic_ = nullptr;
};

}  // namespace hab::ctl

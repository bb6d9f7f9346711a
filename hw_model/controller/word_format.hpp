#pragma once
// The number format of the pyramid's words (radiance sums, minima and maxima): fp32, fp16,
// bfloat16, or saturating two's-complement fixed point with `integer_bits` bits above the
// binary point (sign not included) and `fraction_bits` below it. Every stored value is
// quantized to the format (round to nearest, ties to even); a value beyond the format's
// largest finite magnitude saturates to it and is counted.
//
// Values are held in float: every format here is a subset of float (fixed point is limited to
// integer_bits + fraction_bits <= 24), so holding them in float loses nothing.
#include <cmath>
#include <cstdint>
#include <string>

namespace hab::ctl {

enum class WordKind : uint8_t { fp32, fp16, bf16, fixed };

struct WordFormat {
    WordKind kind = WordKind::fp32;
    int integer_bits = 0;   // fixed only
    int fraction_bits = 0;  // fixed only

    static WordFormat fp32() { return {WordKind::fp32, 0, 0}; }
    static WordFormat fp16() { return {WordKind::fp16, 0, 0}; }
    static WordFormat bf16() { return {WordKind::bf16, 0, 0}; }
    // Throws std::invalid_argument unless 0 <= integer_bits, 0 <= fraction_bits and
    // 1 <= integer_bits + fraction_bits <= 24.
    static WordFormat fixed(int integer_bits, int fraction_bits);

    uint32_t bytes() const;      // storage of one word
    double max_value() const;    // the largest finite value
    std::string name() const;    // "fp32", "fp16", "bfloat16", "fixed<i>.<f>"

    // v rounded to the format; sets `saturated` (leaves it alone otherwise) when |v| was
    // beyond max_value() (also for an infinite v). NaN becomes 0 and counts as saturated.
    float quantize(double v, bool& saturated) const {
        if (kind == WordKind::fp32) {  // the common case, inline: a finite float is the answer
            const float f = static_cast<float>(v);
            if (std::isfinite(f)) return f;
        }
        return quantize_general(v, saturated);
    }
    float quantize_general(double v, bool& saturated) const;  // every case

    friend bool operator==(const WordFormat&, const WordFormat&) = default;
};

}  // namespace hab::ctl

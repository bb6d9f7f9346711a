#include "hw_model/controller/word_format.hpp"

#include <cfloat>
#include <cmath>
#include <stdexcept>

namespace hab::ctl {

WordFormat WordFormat::fixed(int integer_bits, int fraction_bits) {
    if (integer_bits < 0 || fraction_bits < 0 || integer_bits + fraction_bits < 1 || integer_bits + fraction_bits > 24) {
        throw std::invalid_argument("fixed point with " + std::to_string(integer_bits) + " integer and " +
                                    std::to_string(fraction_bits) +
                                    " fraction bits: need integer_bits, fraction_bits >= 0 and 1 <= their sum <= 24");
    }
    return {WordKind::fixed, integer_bits, fraction_bits};
}

uint32_t WordFormat::bytes() const {
    switch (kind) {
        case WordKind::fp32: return 4;
        case WordKind::fp16: return 2;
        case WordKind::bf16: return 2;
        case WordKind::fixed: return static_cast<uint32_t>((1 + integer_bits + fraction_bits + 7) / 8);
    }
    return 4;
}

double WordFormat::max_value() const {
    switch (kind) {
        case WordKind::fp32: return static_cast<double>(FLT_MAX);
        case WordKind::fp16: return 65504.0;
        case WordKind::bf16: return (2.0 - std::ldexp(1.0, -7)) * std::ldexp(1.0, 127);
        case WordKind::fixed: return std::ldexp(1.0, integer_bits) - std::ldexp(1.0, -fraction_bits);
    }
    return 0.0;
}

std::string WordFormat::name() const {
    switch (kind) {
        case WordKind::fp32: return "fp32";
        case WordKind::fp16: return "fp16";
        case WordKind::bf16: return "bfloat16";
        case WordKind::fixed: return "fixed" + std::to_string(integer_bits) + "." + std::to_string(fraction_bits);
    }
    return "?";
}

namespace {

// v rounded to `significand_bits` bits (the leading one included), with exponents below
// min_exponent rounded on the subnormal grid 2^(min_exponent - significand_bits + 1).
double round_to_float_grid(double v, int significand_bits, int min_exponent) {
    if (v == 0.0) return v;
    int e2 = 0;
    std::frexp(v, &e2);  // |v| = m 2^e2, m in [0.5, 1): the leading bit has weight 2^(e2-1)
    const int exponent = std::max(e2 - 1, min_exponent);
    const double ulp = std::ldexp(1.0, exponent - significand_bits + 1);
    return std::nearbyint(v / ulp) * ulp;  // default rounding mode: nearest, ties to even
}

}  // namespace

float WordFormat::quantize_general(double v, bool& saturated) const {
    if (kind == WordKind::fp32) {  // the common case: a finite float is the answer (NaN, Inf and overflow below)
        const float f = static_cast<float>(v);
        if (std::isfinite(f)) return f;
    }
    if (std::isnan(v)) {
        saturated = true;
        return 0.0f;
    }
    const double max = max_value();
    double q = v;
    switch (kind) {
        case WordKind::fp32: {
            if (std::isinf(v)) break;
            const float f = static_cast<float>(v);
            if (std::isinf(f)) break;
            return f;
        }
        case WordKind::fp16: q = std::isinf(v) ? v : round_to_float_grid(v, 11, -14); break;
        case WordKind::bf16: q = std::isinf(v) ? v : round_to_float_grid(v, 8, -126); break;
        case WordKind::fixed: {
            const double scale = std::ldexp(1.0, fraction_bits);
            q = std::isinf(v) ? v : std::nearbyint(v * scale) / scale;
            const double min = -std::ldexp(1.0, integer_bits);
            if (q < min) {
                saturated = true;
                return static_cast<float>(min);
            }
            break;
        }
    }
    if (q > max) {
        saturated = true;
        return static_cast<float>(max);
    }
    if (q < -max) {
        saturated = true;
        return static_cast<float>(-max);
    }
    return static_cast<float>(q);
}

}  // namespace hab::ctl

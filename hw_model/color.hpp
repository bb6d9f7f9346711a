#pragma once
// RGB triples. `Rgb` is what a renderer returns per sample (float32, as a GPU does);
// `RgbT<Real>` is the golden model's arithmetic type (double for the reference, float to
// mirror an fp32 pyramid bit for bit).
#include <array>
#include <cstddef>
#include <cmath>

namespace hab {

inline constexpr int kChannels = 3;

template <class Real>
struct RgbT {
    std::array<Real, kChannels> c{};

    constexpr Real& operator[](int i) { return c[static_cast<size_t>(i)]; }
    constexpr Real operator[](int i) const { return c[static_cast<size_t>(i)]; }

    friend constexpr bool operator==(const RgbT&, const RgbT&) = default;

    template <class Other>
    static constexpr RgbT from(const RgbT<Other>& o) {
        return {{static_cast<Real>(o[0]), static_cast<Real>(o[1]), static_cast<Real>(o[2])}};
    }
    static constexpr RgbT splat(Real v) { return {{v, v, v}}; }
};

using Rgb = RgbT<float>;

template <class Real>
bool all_finite(const RgbT<Real>& v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace hab

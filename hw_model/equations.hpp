#pragma once
// The equations of ALGORITHM.md §4 and §5, one function each, shared by the golden model and
// the controller's refiner so that both compute the same thing in the same order. Real is
// the arithmetic type (double for the reference, float for an fp32 pyramid, ctl::WordReal
// for the refiner of an fp16, bfloat16 or fixed-point pyramid).
#include <cmath>

#include "hw_model/color.hpp"
#include "hw_model/sample_statistics.hpp"

namespace hab::equations {

// --- §4 Estimates ----------------------------------------------------------------------

// E_l(p) = (1/N_l) · Σ_(i < N_l) Ls(p, t_i)  (§4)
template <class Real>
RgbT<Real> estimate_value(const SampleStatistics<Real>& e) {
    return e.mean();
}

// --- §5 Reconstruction ---------------------------------------------------------------------

// (1/k) Σ_j v(q_j), summed in the canonical neighbour order (§1).
template <class Real>
RgbT<Real> neighbour_mean(const RgbT<Real>* values, int k) {
    RgbT<Real> mean{};
    for (int c = 0; c < kChannels; ++c) {
        Real s = 0;
        for (int j = 0; j < k; ++j) s += values[j][c];
        mean[c] = s / static_cast<Real>(k);
    }
    return mean;
}

// pred = (1/k) Σ_j L̂(q_j): bilinear interpolation of level l-1  (§5)
template <class Real>
RgbT<Real> predictor(const RgbT<Real>* reconstructed_neighbours, int k) {
    return neighbour_mean(reconstructed_neighbours, k);
}

// λ = E_l(p) - (1/k) Σ_j E_l(q_j)  (§5, the paper's equation (4))
template <class Real>
RgbT<Real> corrector(const RgbT<Real>& estimate_p, const RgbT<Real>* estimate_neighbours, int k) {
    const RgbT<Real> mean = neighbour_mean(estimate_neighbours, k);
    RgbT<Real> lambda;
    for (int c = 0; c < kChannels; ++c) lambda[c] = estimate_p[c] - mean[c];
    return lambda;
}

// c = pred + λ  (§5, equation (4))
template <class Real>
RgbT<Real> candidate(const RgbT<Real>& pred, const RgbT<Real>& lambda) {
    RgbT<Real> c;
    for (int i = 0; i < kChannels; ++i) c[i] = pred[i] + lambda[i];
    return c;
}

// C(a, b) = |a - b| / (a + b) when a + b > 0, else 0  (§5)
template <class Real>
Real contrast(Real a, Real b) {
    using std::abs;  // (and the word format's abs, by argument-dependent lookup)
    const Real s = a + b;
    return s > 0 ? abs(a - b) / s : Real(0);
}

// Criterion 1: c leaves the valid range [0, L_max] in some channel  (§5)
template <class Real>
bool leaves_valid_range(const RgbT<Real>& c, Real radiance_bound) {
    for (int i = 0; i < kChannels; ++i) {
        if (c[i] < 0 || c[i] > radiance_bound) return true;
    }
    return false;
}

// Criterion 2: C(c, E_l(p)) > T1 in some channel  (§5)
template <class Real>
bool candidate_contrasts_with_estimate(const RgbT<Real>& c, const RgbT<Real>& estimate_p, const RgbT<Real>& t1) {
    for (int i = 0; i < kChannels; ++i) {
        if (contrast(c[i], estimate_p[i]) > t1[i]) return true;
    }
    return false;
}

// Criterion 3: C(min_l(r), max_l(r)) > T2 in some channel, for r = p or a neighbour  (§5)
template <class Real>
bool has_inherent_contrast(const SampleStatistics<Real>& e, const RgbT<Real>& t2) {
    for (int i = 0; i < kChannels; ++i) {
        if (contrast(e.min[i], e.max[i]) > t2[i]) return true;
    }
    return false;
}

}  // namespace hab::equations

#pragma once
// The equations of ALGORITHM.md §4, §5, §9 and §10, one function each, shared by the golden model and
// the controller's refiner so that both compute the same thing in the same order. Real is
// the arithmetic type (double for the reference, float for an fp32 pyramid, ctl::WordReal
// for the refiner of an fp16, bfloat16 or fixed-point pyramid).
#include <cmath>

#include <algorithm>

#include "hw_model/color.hpp"
#include "hw_model/geometry.hpp"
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

// The mean over the neighbours q_j whose bit j is set in `used`, summed in the canonical order
// (the surface predictor's subset; with every bit set the same sums as neighbour_mean).
template <class Real>
RgbT<Real> neighbour_subset_mean(const RgbT<Real>* values, int k, uint8_t used) {
    RgbT<Real> mean{};
    int count = 0;
    for (int j = 0; j < k; ++j) count += (used >> j) & 1;
    for (int c = 0; c < kChannels; ++c) {
        Real s = 0;
        for (int j = 0; j < k; ++j) {
            if (used & (1u << j)) s += values[j][c];
        }
        mean[c] = s / static_cast<Real>(count);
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

// λ over the neighbours whose bit is set in `used` (the surface predictor's subset)
template <class Real>
RgbT<Real> corrector_over(const RgbT<Real>& estimate_p, const RgbT<Real>* estimate_neighbours, int k, uint8_t used) {
    const RgbT<Real> mean = neighbour_subset_mean(estimate_neighbours, k, used);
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

// hab's extension of criterion 3 (docs/design.md, "Shared zeros"): p and each neighbour in
// `used` have the same number z > 0 of samples that are 0 in every channel. On a plane the light
// samples below its horizon are the same for every point, and the shared stream gives them all
// the same t_i: their zeros make C(min, max) = 1 everywhere on it while the estimates stay
// smooth; an occluder's penumbra changes the number from point to point.
template <class Real>
bool zeros_shared_by_neighbourhood(const SampleStatistics<Real>& p, const SampleStatistics<Real>* q, int k,
                                   uint8_t used) {
    if (p.zeros == 0) return false;
    for (int j = 0; j < k; ++j) {
        if ((used & (1u << j)) && q[j].zeros != p.zeros) return false;
    }
    return true;
}

// --- §9 Criterion 4: geometry from the Z pyramid --------------------------------------------

// Which part of criterion 4 fired (statistics: localization.geometry.<name>).
enum GeometryPart : uint8_t {
    geometry_id = 1 << 0,       // (a) the support holds more than one object (or an object and nothing)
    geometry_normal = 1 << 1,   // (b) acos(nmin) > T_n
    geometry_plane = 1 << 2,    // (c) the plane predictor of 1/z fails at p
    geometry_between = 1 << 3,  // (d) 1/z leaves its corners' range inside the support
};

// What criterion 4 reads for p ∈ Δ_l: Z_l(p), and iz of p, of its neighbours q_j (canonical
// order) and of the four corner pixels of its support.
struct GeometryInputs {
    ZAggregate support;
    float iz_p = 0.0f;
    int k = 0;
    float iz_q[4] = {};
    float iz_corner[4] = {};
};

// Criterion 4 (§9): the parts (a)-(d) that fire; none when the support holds only background.
// (b) is tested as nmin < cos T_n, the same comparison without the arc cosine.
inline uint8_t geometry_changes(const GeometryInputs& g, float cos_normal_threshold, float depth_threshold) {
    const ZAggregate& z = g.support;
    if (z.id == kNoObject) return 0;
    uint8_t parts = 0;
    if (z.id == kMixedObject) parts |= geometry_id;
    if (z.nmin < cos_normal_threshold) parts |= geometry_normal;
    float sum = 0.0f;
    for (int j = 0; j < g.k; ++j) sum += g.iz_q[j];
    const float plane = sum / static_cast<float>(g.k);
    if (std::abs(g.iz_p - plane) > depth_threshold * g.iz_p) parts |= geometry_plane;
    float lo = g.iz_corner[0], hi = g.iz_corner[0];
    for (int c = 1; c < 4; ++c) {
        lo = std::min(lo, g.iz_corner[c]);
        hi = std::max(hi, g.iz_corner[c]);
    }
    if (z.izmax > (1.0f + depth_threshold) * hi || z.izmin < (1.0f - depth_threshold) * lo) parts |= geometry_between;
    return parts;
}

// --- Surface prediction (hab's extension of §9; docs/design.md, "Surface prediction") -------

// What the surface predictor reads: the per-pixel aggregates (§9) of p and of its neighbours
// q_j (canonical order).
struct SurfaceInputs {
    int32_t id_p = kNoObject;
    Vec3 normal_p{};
    float iz_p = 0.0f;
    int k = 0;
    int32_t id_q[4] = {kNoObject, kNoObject, kNoObject, kNoObject};
    Vec3 normal_q[4] = {};
    float iz_q[4] = {};
    bool emitter_adjacent = false;  // p's pixel or one of its 8 adjacent pixels has an emitter sample
};

// The neighbours on p's own surface, a bit per q_j: none when p's pixel is MIXED or an emitter
// is at most a pixel away (an emitter's edge through p's pixel that its N_g primary samples
// missed would be predicted without its Le, which is far above any reflected radiance); else the q_j
// whose pixel shows p's object (or, for a pixel that hit nothing, nothing either) with
// n̄(q_j) · n̄(p) >= cos T_n, and none at all unless their mean 1/z predicts p's within T_z
// (criterion 4 (c) on the subset: a step between faces of one object is not one surface).
inline uint8_t same_surface_neighbours(const SurfaceInputs& s, float cos_normal_threshold, float depth_threshold) {
    if (s.id_p == kMixedObject) return 0;
    if (s.emitter_adjacent) return 0;
    const bool background = s.id_p == kNoObject;
    uint8_t used = 0;
    int count = 0;
    float iz_sum = 0.0f;
    for (int j = 0; j < s.k; ++j) {
        if (s.id_q[j] != s.id_p) continue;
        if (!background && dot(s.normal_q[j], s.normal_p) < cos_normal_threshold) continue;
        used = static_cast<uint8_t>(used | (1u << j));
        iz_sum += s.iz_q[j];
        ++count;
    }
    if (count == 0) return 0;
    if (!background && std::abs(s.iz_p - iz_sum / static_cast<float>(count)) > depth_threshold * s.iz_p) return 0;
    return used;
}

// A one-sided prediction `mine` (the subset's mean) is risky where a coverage `coverage` of the
// other side (the mean `other` of the neighbours left out), which p's primary samples may have
// missed, would move p's value by a contrast above T1 (criterion 2's test) in some channel:
// an edge between similar radiances is predicted, one between a lit and a dark surface is not.
template <class Real>
bool one_sided_prediction_risky(const RgbT<Real>& mine, const RgbT<Real>& other, Real coverage, const RgbT<Real>& t1) {
    for (int c = 0; c < kChannels; ++c) {
        const Real mixed = mine[c] + (other[c] - mine[c]) * coverage;
        if (contrast(mixed, mine[c]) > t1[c]) return true;
    }
    return false;
}

// --- §10 Demodulated shading ------------------------------------------------------------------

// L̂ = L̄e + ρ̄ · D̂  (§10)
template <class Real>
RgbT<Real> remodulated(const Rgb& emission, const Rgb& albedo, const RgbT<Real>& reflected) {
    RgbT<Real> out;
    for (int c = 0; c < kChannels; ++c) {
        out[c] = static_cast<Real>(emission[c]) + static_cast<Real>(albedo[c]) * reflected[c];
    }
    return out;
}

// The same with an emission term of Real (an emitter edge's, below).
template <class Real>
RgbT<Real> remodulated_with_edge(const RgbT<Real>& emission, const Rgb& albedo, const RgbT<Real>& reflected) {
    RgbT<Real> out;
    for (int c = 0; c < kChannels; ++c) out[c] = emission[c] + static_cast<Real>(albedo[c]) * reflected[c];
    return out;
}

// hab's extension (docs/design.md, "Emitter edges"): a pixel estimated from its own n samples
// with its emission term taken from more primary samples, a control variate with coefficient 1:
// mean_n(Ls) - mean_n(Le) + mean_Ne(Le). Unbiased; it removes the coverage noise of an emitter
// the pixel's own samples hit too rarely (a sliver of an emitter far brighter than the display).
template <class Real>
RgbT<Real> with_edge_emission(const RgbT<Real>& own_radiance, const RgbT<Real>& own_emission,
                              const RgbT<Real>& edge_emission) {
    RgbT<Real> out;
    for (int c = 0; c < kChannels; ++c) out[c] = own_radiance[c] - own_emission[c] + edge_emission[c];
    return out;
}

}  // namespace hab::equations

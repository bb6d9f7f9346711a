#pragma once
// The decision of ALGORITHM.md §5 (and §9's criterion 4) for one new point p ∈ Δ_l, l >= 1:
// interpolate, take the predictor-corrector candidate, or localize, and why. One step shared by the golden model
// (hw_model/golden_model.cpp) and the controller's refiner (hw_model/controller/refiner.cpp):
// each gathers the point's inputs from its own storage and calls decide_point; the equations
// themselves are in hw_model/equations.hpp. The reasons are one table (kLocalizationReasons),
// read by the reports, the statistics and the localization map.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "hw_model/color.hpp"
#include "hw_model/equations.hpp"
#include "hw_model/geometry.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/sample_statistics.hpp"

namespace hab {

// Why a point was localized: a bit per criterion.
enum LocalizationReason : uint8_t {
    reason_none = 0,
    reason_range = 1 << 0,                // 1. c leaves [0, L_max]
    reason_candidate_contrast = 1 << 1,   // 2. C(c, E_l(p)) > T1
    reason_inherent_contrast = 1 << 2,    // 3. C(min_l(r), max_l(r)) > T2
    reason_neighbour_localized = 1 << 3,  // N_l = 0 and a neighbour was localized (propagation on)
    reason_geometry = 1 << 4,             // 4. the Z pyramid sees an edge, a crease or a step (§9)
};

// Not a localization reason: the mark a point that is not localized carries in the per-point
// reasons (Reconstruction::reasons, the dump's `reasons` channel) when criterion 4 fired on it
// and the surface predictor predicted it from its own surface (the localization map's colour,
// studies/error_by_reason.py). No row of kLocalizationReasons has it, so no count reads it.
inline constexpr uint8_t kSurfacePredictedMark = 1 << 7;

struct LocalizationReasonRow {
    LocalizationReason bit;
    const char* id;     // statistics: localization.reason.<id>
    const char* label;  // reports
};

// Every reason, in bit order.
inline constexpr std::array<LocalizationReasonRow, 5> kLocalizationReasons{{
    {reason_range, "range", "range"},
    {reason_candidate_contrast, "candidate_contrast", "candidate contrast"},
    {reason_inherent_contrast, "inherent_contrast", "inherent contrast"},
    {reason_neighbour_localized, "neighbour_localized", "neighbour localized"},
    {reason_geometry, "geometry", "geometry"},
}};

// The parts of criterion 4 (equations::GeometryPart), in bit order.
struct GeometryPartRow {
    uint8_t bit;
    const char* id;     // statistics: localization.geometry.<id>
    const char* label;  // reports
};
inline constexpr std::array<GeometryPartRow, 4> kGeometryParts{{
    {equations::geometry_id, "object", "object"},
    {equations::geometry_normal, "normal", "normal"},
    {equations::geometry_plane, "plane", "plane"},
    {equations::geometry_between, "between", "between"},
}};

// The constants of the comparators: T1 = t1_scale · T, T2 = t2_scale · T and L_max, exact in
// Real (an infinite threshold stays infinite).
template <class Real>
struct DecisionConstants {
    RgbT<Real> t1;
    RgbT<Real> t2;
    Real radiance_bound;
    bool propagate_localization;
    // Criterion 4 (§9), in float (the Z pyramid's format): cos T_n and T_z.
    float cos_normal_threshold = -1.0f;
    float depth_threshold = 0.0f;
    // The surface predictor: the coverage of another surface that N_g primary samples can miss, 1/N_g.
    Real undetected_coverage = 0;
    // Criterion 3's shared-zeros exemption (equations::zeros_shared_by_neighbourhood).
    bool shared_zeros = false;
};

template <class Real>
DecisionConstants<Real> decision_constants(const RgbT<double>& thresholds, double t1_scale, double t2_scale,
                                           double radiance_bound, bool propagate_localization,
                                           double normal_threshold_degrees = 180.0, double depth_threshold = 0.0,
                                           uint32_t surface_primary_spp = 0, bool shared_zeros = false) {
    DecisionConstants<Real> k;
    k.shared_zeros = shared_zeros;
    if (surface_primary_spp > 0) k.undetected_coverage = static_cast<Real>(1.0f / static_cast<float>(surface_primary_spp));
    k.cos_normal_threshold = static_cast<float>(std::cos(normal_threshold_degrees * 3.14159265358979323846 / 180.0));
    k.depth_threshold = static_cast<float>(depth_threshold);
    for (int c = 0; c < kChannels; ++c) {
        k.t1[c] = static_cast<Real>(t1_scale * thresholds[c]);
        k.t2[c] = static_cast<Real>(t2_scale * thresholds[c]);
    }
    k.radiance_bound = static_cast<Real>(radiance_bound);
    k.propagate_localization = propagate_localization;
    return k;
}

// The same constants in another arithmetic type (exact: every constant is a float value).
template <class Real, class Other>
DecisionConstants<Real> converted(const DecisionConstants<Other>& k) {
    return {RgbT<Real>::from(k.t1), RgbT<Real>::from(k.t2), static_cast<Real>(k.radiance_bound),
            k.propagate_localization, k.cos_normal_threshold, k.depth_threshold,
            static_cast<Real>(k.undetected_coverage), k.shared_zeros};
}

// What the decision reads for p with neighbours q_1 … q_k (canonical order, ALGORITHM.md §1).
template <class Real>
struct PointInputs {
    int k = 0;
    RgbT<Real> neighbour_values[4];  // L̂(q_j)
    bool neighbour_localized = false;  // some q_j is LOCAL or FAILSAFE
    bool has_estimates = false;        // N_l > 0: the level-l records below are set
    SampleStatistics<Real> estimate_p;
    SampleStatistics<Real> estimate_q[4];
    const equations::GeometryInputs* geometry = nullptr;  // criterion 4 on: what it reads
    const equations::SurfaceInputs* surface = nullptr;    // the surface predictor on: what it reads
};

// Criterion 4's inputs for p ∈ Δ_l from Z_l(p) and the per-pixel 1/z (iz_of(Pixel) -> float).
template <class IzOf>
equations::GeometryInputs geometry_inputs(const Lattice& lattice, const ZAggregate& support, Pixel p, int level,
                                          const Neighbours& nb, IzOf iz_of) {
    equations::GeometryInputs g;
    g.support = support;
    g.iz_p = iz_of(p);
    g.k = nb.count;
    for (int j = 0; j < nb.count; ++j) g.iz_q[j] = iz_of(nb.q[j]);
    Pixel corners[4];
    support_corners(lattice, p, level, corners);
    for (int c = 0; c < 4; ++c) g.iz_corner[c] = iz_of(corners[c]);
    return g;
}

// The surface predictor's inputs for p from the per-pixel aggregates (geometry_of(Pixel) ->
// const PixelGeometry&).
template <class GeometryOf>
equations::SurfaceInputs surface_inputs(const Lattice& lattice, Pixel p, const Neighbours& nb, GeometryOf geometry_of) {
    equations::SurfaceInputs s;
    for (int y = std::max(0, p.y - 1); y <= std::min(lattice.padded_height() - 1, p.y + 1); ++y) {
        for (int x = std::max(0, p.x - 1); x <= std::min(lattice.padded_width() - 1, p.x + 1); ++x) {
            if (geometry_of(Pixel{x, y}).emitter_samples > 0) s.emitter_adjacent = true;
        }
    }
    const PixelGeometry& gp = geometry_of(p);
    s.id_p = gp.id;
    s.normal_p = gp.normal;
    s.iz_p = gp.iz;
    s.k = nb.count;
    for (int j = 0; j < nb.count; ++j) {
        const PixelGeometry& gq = geometry_of(nb.q[j]);
        s.id_q[j] = gq.id;
        s.normal_q[j] = gq.normal;
        s.iz_q[j] = gq.iz;
    }
    return s;
}

enum class PointOutcome : uint8_t { interpolated, hierarchical, localized };

template <class Real>
struct PointDecision {
    PointOutcome outcome = PointOutcome::interpolated;
    uint8_t reasons = reason_none;
    uint8_t geometry_parts = 0;  // equations::GeometryPart bits when reason_geometry
    // Criterion 4 fired, and the surface predictor took p from its neighbours on p's surface
    // instead of localizing it (the outcome is then interpolated or hierarchical).
    bool surface_predicted = false;
    // Criterion 3 fired, and the shared-zeros exemption set it aside.
    bool zeros_exempted = false;
    RgbT<Real> value{};     // L̂(p) unless localized: pred (interpolated) or c (hierarchical)
    RgbT<Real> estimate{};  // E_l(p), when has_estimates
    RgbT<Real> lambda{};    // λ, when has_estimates
};

// ALGORITHM.md §5 and §9, for p ∈ Δ_l, l >= 1; with the surface predictor (docs/design.md),
// where criterion 4 fires, §5 on the neighbours on p's own surface when it has any.
template <class Real>
PointDecision<Real> decide_point(const PointInputs<Real>& in, const DecisionConstants<Real>& k) {
    using namespace equations;
    PointDecision<Real> d;
    const uint8_t all = static_cast<uint8_t>((1u << in.k) - 1u);
    uint8_t used = all;    // the neighbours the prediction and criterion 3 read
    bool surface = false;  // criterion 4 fired and p's surface predicts it
    if (in.geometry != nullptr) {
        d.geometry_parts = geometry_changes(*in.geometry, k.cos_normal_threshold, k.depth_threshold);
        if (d.geometry_parts != 0) d.reasons |= reason_geometry;
        if (d.geometry_parts != 0 && in.surface != nullptr) {
            const uint8_t same = same_surface_neighbours(*in.surface, k.cos_normal_threshold, k.depth_threshold);
            const uint8_t other = static_cast<uint8_t>(all & ~same);
            const bool risky = same != 0 && other != 0 &&
                               one_sided_prediction_risky(neighbour_subset_mean(in.neighbour_values, in.k, same),
                                                          neighbour_subset_mean(in.neighbour_values, in.k, other),
                                                          k.undetected_coverage, k.t1);
            if (same != 0 && !risky) {
                used = same;
                surface = true;
                d.reasons = reason_none;
            }
        }
    }
    const bool subset = used != all;
    const RgbT<Real> pred = subset ? neighbour_subset_mean(in.neighbour_values, in.k, used)
                                   : predictor(in.neighbour_values, in.k);
    if (!in.has_estimates) {
        // N_l = 0: interpolate, unless the geometry changes (criterion 4 applies here too) or
        // propagation localizes p beside a localized neighbour.
        if (k.propagate_localization && in.neighbour_localized) d.reasons |= reason_neighbour_localized;
        if (d.reasons != reason_none) {
            if (surface) d.reasons |= reason_geometry;  // localized: criterion 4 fired as well
            d.outcome = PointOutcome::localized;
        } else {
            d.value = pred;
            d.outcome = PointOutcome::interpolated;
            d.surface_predicted = surface;
        }
        return d;
    }
    RgbT<Real> neighbour_estimates[4];
    for (int j = 0; j < in.k; ++j) neighbour_estimates[j] = estimate_value(in.estimate_q[j]);
    d.estimate = estimate_value(in.estimate_p);
    d.lambda = subset ? corrector_over(d.estimate, neighbour_estimates, in.k, used)
                      : corrector(d.estimate, neighbour_estimates, in.k);
    const RgbT<Real> c = candidate(pred, d.lambda);
    uint8_t reasons = d.reasons;
    if (leaves_valid_range(c, k.radiance_bound)) reasons |= reason_range;
    if (candidate_contrasts_with_estimate(c, d.estimate, k.t1)) reasons |= reason_candidate_contrast;
    bool inherent = has_inherent_contrast(in.estimate_p, k.t2);
    for (int j = 0; j < in.k && !inherent; ++j) {
        if (used & (1u << j)) inherent = has_inherent_contrast(in.estimate_q[j], k.t2);
    }
    if (inherent && k.shared_zeros && zeros_shared_by_neighbourhood(in.estimate_p, in.estimate_q, in.k, used)) {
        inherent = false;
        d.zeros_exempted = true;
    }
    if (inherent) reasons |= reason_inherent_contrast;
    if (reasons != reason_none && surface) reasons |= reason_geometry;
    d.reasons = reasons;
    if (reasons == reason_none) {
        d.value = c;
        d.outcome = PointOutcome::hierarchical;
        d.surface_predicted = surface;
    } else {
        d.outcome = PointOutcome::localized;
    }
    return d;
}

}  // namespace hab

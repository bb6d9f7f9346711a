#pragma once
// A renderer that evaluates a C++ integrand Ls exactly per sample on the CPU. The analytic
// scenes are FunctionRenderers; tests build their own (constant, bilinear, …) the same way.
#include <functional>
#include <memory>

#include "hw_model/renderer.hpp"
#include "hw_model/sampler.hpp"

namespace hab {

struct SampleContext {
    Pixel pixel;          // the (padded) pixel being shaded
    double film_x = 0.0;  // film position in pixel units: pixel.x + t[0]
    double film_y = 0.0;  // pixel.y + t[1]
    int image_width = 0;  // the unpadded W x H the camera is defined for
    int image_height = 0;
    uint32_t sample_index = 0;
    const float* t = nullptr;  // t_i[0 .. dimensions-1]
    int dimensions = 0;
};

struct ShadedSample {
    Rgb radiance;
    float depth = 0.0f;
    Rgb reflected{};  // D of Ls = Le + ρ·D (ALGORITHM.md §10), for a scene that splits_shading
};

using Integrand = std::function<ShadedSample(const SampleContext&)>;
// The primary hit of the sample's view ray (ALGORITHM.md §9), for a scene with primary_passes.
using PrimaryFunction = std::function<PrimarySample(const SampleContext&)>;

class FunctionRenderer : public Renderer {
public:
    // The sampler must have exactly info.sample_dimensions dimensions; `primary` is required
    // when info.primary_passes is set.
    FunctionRenderer(SceneInfo info, std::shared_ptr<const Sampler> sampler, Integrand integrand,
                     PrimaryFunction primary = {});

    const SceneInfo& scene() const override { return info_; }
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override;
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override;

    const Sampler& sampler() const { return *sampler_; }

private:
    SceneInfo info_;
    std::shared_ptr<const Sampler> sampler_;
    Integrand integrand_;
    PrimaryFunction primary_;

    // Calls f(k, pixel, i, ctx) for every entry of the request, ctx holding the sample.
    template <class F>
    void for_each_sample(const Lattice& lattice, const ShadeRequest& request, const std::vector<Pixel>& pixels, F f) const;
};

}  // namespace hab

#pragma once
// Test renderers: integrands written in the test, and a decorator that counts every sample the
// renderer is asked for, per pixel.
#include <map>
#include <memory>
#include <utility>

#include "hw_model/renderer.hpp"
#include "hw_model/sampler.hpp"
#include "raster/function_renderer.hpp"

namespace hab::test {

inline std::unique_ptr<FunctionRenderer> integrand_renderer(Integrand f, int dimensions = 2, uint64_t seed = 7,
                                                            SamplerKind kind = SamplerKind::random) {
    SceneInfo info{"test", "an integrand written by a test", dimensions, 1.0f, 0, 0};
    return std::make_unique<FunctionRenderer>(info, make_sampler(kind, seed, dimensions), std::move(f));
}

// Grey radiance v in every channel.
inline ShadedSample grey(double v) {
    const float f = static_cast<float>(v);
    return ShadedSample{Rgb{{f, f, f}}, 1.0f};
}

class CountingRenderer : public Renderer {
public:
    explicit CountingRenderer(Renderer& inner) : inner_(inner) {}
    const SceneInfo& scene() const override { return inner_.scene(); }
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override {
        inner_.shade(lattice, request, out);
        ++calls;
        total += static_cast<uint64_t>(out.pixels.size()) * out.sample_count;
        for (const Pixel& p : out.pixels) per_pixel[{p.x, p.y}] += out.sample_count;
    }
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override {
        inner_.primary(lattice, request, out);
        primary_total += static_cast<uint64_t>(out.pixels.size()) * out.sample_count;
    }
    uint64_t primary_total = 0;
    uint64_t calls = 0;
    uint64_t total = 0;
    std::map<std::pair<int, int>, uint64_t> per_pixel;

private:
    Renderer& inner_;
};

}  // namespace hab::test

#include "raster/function_renderer.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace hab {

FunctionRenderer::FunctionRenderer(SceneInfo info, std::shared_ptr<const Sampler> sampler, Integrand integrand,
                                   PrimaryFunction primary)
    : info_(std::move(info)), sampler_(std::move(sampler)), integrand_(std::move(integrand)), primary_(std::move(primary)) {
    if (!sampler_) throw std::invalid_argument("scene '" + info_.name + "' needs a sampler");
    if (sampler_->dimensions() != info_.sample_dimensions) {
        throw std::invalid_argument("scene '" + info_.name + "' needs " + std::to_string(info_.sample_dimensions) +
                                    " sample dimensions but the sampler has " +
                                    std::to_string(sampler_->dimensions()));
    }
    if (info_.primary_passes && !primary_) {
        throw std::invalid_argument("scene '" + info_.name + "' declares primary passes but gives no primary function");
    }
}

namespace {

void require_samples(const ShadeRequest& request) {
    if (request.end_sample <= request.first_sample) {
        throw std::invalid_argument("empty sample range [" + std::to_string(request.first_sample) + ", " +
                                    std::to_string(request.end_sample) + ")");
    }
}

}  // namespace

template <class F>
void FunctionRenderer::for_each_sample(const Lattice& lattice, const ShadeRequest& request,
                                       const std::vector<Pixel>& pixels, F f) const {
    const int dims = info_.sample_dimensions;
    std::vector<float> t(static_cast<size_t>(dims));
    SampleContext ctx;
    ctx.image_width = lattice.width();
    ctx.image_height = lattice.height();
    ctx.t = t.data();
    ctx.dimensions = dims;
    // The shared stream's t_i are every pixel's: computed once per request, not once per pixel.
    const bool shared = request.stream == SampleStream::shared;
    std::vector<float> shared_t;
    if (shared) {
        shared_t.reserve(static_cast<size_t>(request.sample_count()) * static_cast<size_t>(dims));
        for (uint32_t i = request.first_sample; i < request.end_sample; ++i) {
            for (int d = 0; d < dims; ++d) shared_t.push_back(sampler_->sample(i, d, 0));
        }
    }
    for (size_t k = 0; k < pixels.size(); ++k) {
        const Pixel p = pixels[k];
        const uint64_t stream = shared ? 0 : pixel_stream(p.x, p.y);
        ctx.pixel = p;
        for (uint32_t i = request.first_sample; i < request.end_sample; ++i) {
            const float* shared_ti = shared ? shared_t.data() + static_cast<size_t>(i - request.first_sample) * dims : nullptr;
            for (int d = 0; d < dims; ++d) {
                t[static_cast<size_t>(d)] = shared ? shared_ti[d] : sampler_->sample(i, d, stream);
            }
            ctx.sample_index = i;
            ctx.film_x = p.x + static_cast<double>(t[0]);
            ctx.film_y = p.y + static_cast<double>(t[1]);
            f(k, i, ctx);
        }
    }
}

void FunctionRenderer::shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    require_samples(request);
    if (request.reflected) require_split_shading(info_);
    out.pixels = resolve_pixels(lattice, request.pixels);
    out.first_sample = request.first_sample;
    out.sample_count = request.sample_count();
    const size_t entries = out.pixels.size() * out.sample_count;
    out.radiance.resize(entries);
    out.depth.resize(entries);
    out.reflected.resize(request.reflected ? entries : 0);
    for_each_sample(lattice, request, out.pixels, [&](size_t k, uint32_t i, const SampleContext& ctx) {
        const ShadedSample s = integrand_(ctx);
        const size_t e = out.index(k, i);
        out.radiance[e] = s.radiance;
        out.depth[e] = s.depth;
        if (request.reflected) out.reflected[e] = s.reflected;
    });
}

void FunctionRenderer::primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) {
    require_samples(request);
    require_primary_passes(info_);
    out.pixels = resolve_pixels(lattice, request.pixels);
    out.first_sample = request.first_sample;
    out.sample_count = request.sample_count();
    out.hits.resize(out.pixels.size() * out.sample_count);
    for_each_sample(lattice, request, out.pixels,
                    [&](size_t k, uint32_t i, const SampleContext& ctx) { out.hits[out.index(k, i)] = primary_(ctx); });
}

}  // namespace hab

#include "raster/function_renderer.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace hab {

FunctionRenderer::FunctionRenderer(SceneInfo info, std::shared_ptr<const Sampler> sampler, Integrand integrand)
    : info_(std::move(info)), sampler_(std::move(sampler)), integrand_(std::move(integrand)) {
    if (!sampler_) throw std::invalid_argument("scene '" + info_.name + "' needs a sampler");
    if (sampler_->dimensions() != info_.sample_dimensions) {
        throw std::invalid_argument("scene '" + info_.name + "' needs " + std::to_string(info_.sample_dimensions) +
                                    " sample dimensions but the sampler has " +
                                    std::to_string(sampler_->dimensions()));
    }
}

void FunctionRenderer::shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    if (request.end_sample <= request.first_sample) {
        throw std::invalid_argument("empty sample range [" + std::to_string(request.first_sample) + ", " +
                                    std::to_string(request.end_sample) + ")");
    }
    out.pixels = resolve_pixels(lattice, request.pixels);
    out.first_sample = request.first_sample;
    out.sample_count = request.sample_count();
    const size_t entries = out.pixels.size() * out.sample_count;
    out.radiance.resize(entries);
    out.depth.resize(entries);

    const int dims = info_.sample_dimensions;
    std::vector<float> t(static_cast<size_t>(dims));
    SampleContext ctx;
    ctx.image_width = lattice.width();
    ctx.image_height = lattice.height();
    ctx.t = t.data();
    ctx.dimensions = dims;
    for (size_t k = 0; k < out.pixels.size(); ++k) {
        const Pixel p = out.pixels[k];
        const uint64_t stream = request.stream == SampleStream::shared ? 0 : pixel_stream(p.x, p.y);
        ctx.pixel = p;
        for (uint32_t i = request.first_sample; i < request.end_sample; ++i) {
            for (int d = 0; d < dims; ++d) t[static_cast<size_t>(d)] = sampler_->sample(i, d, stream);
            ctx.sample_index = i;
            ctx.film_x = p.x + static_cast<double>(t[0]);
            ctx.film_y = p.y + static_cast<double>(t[1]);
            const ShadedSample s = integrand_(ctx);
            out.radiance[out.index(k, i)] = s.radiance;
            out.depth[out.index(k, i)] = s.depth;
        }
    }
}

}  // namespace hab

// The baselines of ALGORITHM.md §6.
#include "hw_model/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "hw_model/equations.hpp"
#include "hw_model/geometry.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/sample_statistics.hpp"

namespace hab {

namespace {

using PixelAccumulator = SampleStatistics<double>;

Rgb mean_of(const PixelAccumulator& a) { return Rgb::from(a.mean()); }

void require_samples(uint32_t spp, const char* method) {
    if (spp < 1) throw std::invalid_argument(std::string(method) + " needs at least 1 sample per pixel");
}

// Shades samples [first, end) of `pixels` into their accumulators (pixel k of `pixels` owns
// accumulators[k]), in requests small enough to keep one result bounded.
// With `reflected`, the accumulators take D of Ls = Le + ρ·D instead (ALGORITHM.md §10).
void accumulate(Renderer& renderer, const Lattice& lattice, const std::vector<Pixel>& pixels, uint32_t first,
                uint32_t end, SampleStream stream, std::vector<PixelAccumulator>& accumulators, bool reflected = false) {
    constexpr size_t kMaxEntries = size_t{1} << 22;
    if (pixels.empty() || first >= end) return;
    // Sample-major: each request holds every pixel (up to kMaxEntries of them) and as many
    // samples as fit, so that a sample is one pass over the image, not one pass per slice of
    // pixels (at 2500 spp and 256x256, 2500 passes instead of 100 000). Each accumulator still
    // takes its samples in order, so the sums are the same bits either way.
    const size_t pixels_per_batch = std::min(pixels.size(), kMaxEntries);
    ShadeResult result;
    for (size_t begin = 0; begin < pixels.size(); begin += pixels_per_batch) {
        const size_t stop = std::min(pixels.size(), begin + pixels_per_batch);
        const uint32_t samples_per_batch = static_cast<uint32_t>(std::max<size_t>(1, kMaxEntries / (stop - begin)));
        std::vector<Pixel> chunk(pixels.begin() + static_cast<std::ptrdiff_t>(begin),
                                 pixels.begin() + static_cast<std::ptrdiff_t>(stop));
        for (uint32_t a = first; a < end; a += std::min(samples_per_batch, end - a)) {
            const uint32_t b = a + std::min(samples_per_batch, end - a);
            renderer.shade(lattice, ShadeRequest{a, b, PixelSet::list(chunk), stream, reflected}, result);
            const std::vector<Rgb>& values = reflected ? result.reflected : result.radiance;
            if (values.size() != result.radiance.size()) throw std::logic_error("renderer returned no D");
            for (size_t k = 0; k < result.pixels.size(); ++k) {
                for (uint32_t i = a; i < b; ++i) accumulators[begin + k].add(values[result.index(k, i)]);
            }
        }
    }
}

BaselineResult uniform_per_pixel(Renderer& renderer, int width, int height, uint32_t spp, SampleStream stream) {
    const Lattice lattice(width, height, 0);
    const std::vector<Pixel> pixels = lattice.lattice_points(0);
    std::vector<PixelAccumulator> acc(pixels.size());
    accumulate(renderer, lattice, pixels, 0, spp, stream, acc);
    BaselineResult out{Image(width, height), 0, 0};
    for (size_t k = 0; k < pixels.size(); ++k) {
        out.image.at(pixels[k].x, pixels[k].y) = mean_of(acc[k]);
        out.shaded_samples += acc[k].count;
    }
    return out;
}

double contrast(double a, double b) { return a + b > 0 ? std::abs(a - b) / (a + b) : 0.0; }

// Refuses, before anything is allocated, an image whose buffers exceed this machine's memory
// (the golden model's check, ALGORITHM.md is silent): a clear error instead of a crash.
void require_memory(int width, int height, bool adaptive) {
    if (width < 1 || height < 1) return;  // the Lattice reports it
    const uint64_t needed = baseline_memory_bytes(width, height, adaptive);
    const uint64_t limit = physical_memory_bytes();
    if (limit != 0 && needed > limit) {
        const double gib = 1024.0 * 1024.0 * 1024.0;
        throw std::invalid_argument("image " + std::to_string(width) + "x" + std::to_string(height) + " needs " +
                                    std::to_string(static_cast<double>(needed) / gib) +
                                    " GiB for the baseline's buffers, more than the " +
                                    std::to_string(static_cast<double>(limit) / gib) + " GiB of this machine");
    }
}

}  // namespace

uint64_t baseline_memory_bytes(int width, int height, bool adaptive) {
    const uint64_t pixels = static_cast<uint64_t>(std::max(width, 0)) * static_cast<uint64_t>(std::max(height, 0));
    // the pixel list, one accumulator and the image per pixel; adaptive: the refined pixels'
    // list, index and accumulators on top (at most every pixel)
    uint64_t per_pixel = sizeof(Pixel) + sizeof(PixelAccumulator) + sizeof(Rgb);
    if (adaptive) per_pixel += sizeof(Pixel) + sizeof(size_t) + sizeof(PixelAccumulator);
    constexpr uint64_t kShadeResultBytes = (uint64_t{1} << 22) * 24;  // one bounded ShadeResult and its chunk
    return pixels * per_pixel + kShadeResultBytes;
}

BaselineResult render_accumulation_buffer(Renderer& renderer, int width, int height, uint32_t spp) {
    require_samples(spp, "the accumulation buffer");
    require_memory(width, height, false);
    return uniform_per_pixel(renderer, width, height, spp, SampleStream::shared);
}

BaselineResult render_accumulation_buffer_demodulated(Renderer& renderer, int width, int height, uint32_t spp,
                                                      uint32_t primary_spp, uint32_t emitter_edge_samples) {
    require_samples(spp, "the accumulation buffer");
    require_memory(width, height, false);
    require_primary_passes(renderer.scene());
    require_split_shading(renderer.scene());
    const Lattice lattice(width, height, 0);
    const std::vector<PixelGeometry> geometry = render_primary_passes(renderer, lattice, primary_spp);
    const std::vector<Pixel> pixels = lattice.lattice_points(0);
    std::vector<PixelAccumulator> acc(pixels.size());
    accumulate(renderer, lattice, pixels, 0, spp, SampleStream::shared, acc, true);
    const EdgeEmission<double> edges = emitter_edge_samples > 0
                                           ? edge_emission<double>(renderer, lattice, geometry, emitter_edge_samples,
                                                                   [](Pixel) { return 0u; })
                                           : EdgeEmission<double>{};
    BaselineResult out{Image(width, height), 0, 0};
    for (size_t k = 0; k < pixels.size(); ++k) {
        const size_t index = lattice.padded_index(pixels[k]);
        const PixelGeometry& g = geometry[index];
        const EdgeEmission<double>::Entry* edge = edges.find(index);
        out.image.at(pixels[k].x, pixels[k].y) =
            Rgb::from(edge != nullptr ? equations::remodulated_with_edge(edge->all, g.albedo, acc[k].mean())
                                      : equations::remodulated(g.emission, g.albedo, acc[k].mean()));
        out.shaded_samples += acc[k].count;
    }
    out.primary_samples = static_cast<uint64_t>(primary_spp) * pixels.size() +
                          static_cast<uint64_t>(emitter_edge_samples) * edges.pixels.size();
    return out;
}

BaselineResult render_accumulation_buffer_with_edges(Renderer& renderer, int width, int height, uint32_t spp,
                                                     uint32_t primary_spp, uint32_t emitter_edge_samples) {
    require_samples(spp, "the accumulation buffer");
    require_memory(width, height, false);
    require_primary_passes(renderer.scene());
    if (primary_spp < 1 || emitter_edge_samples < 1) {
        throw std::invalid_argument("the accumulation buffer with emitter-edge samples needs at least 1 primary pass and "
                                    "1 emitter-edge sample");
    }
    const Lattice lattice(width, height, 0);
    const std::vector<PixelGeometry> geometry = render_primary_passes(renderer, lattice, primary_spp);
    BaselineResult out = uniform_per_pixel(renderer, width, height, spp, SampleStream::shared);
    const EdgeEmission<double> edges =
        edge_emission<double>(renderer, lattice, geometry, emitter_edge_samples, [spp](Pixel) { return spp; });
    for (size_t k = 0; k < edges.pixels.size(); ++k) {
        const Pixel p = edges.pixels[k];
        const EdgeEmission<double>::Entry& e = edges.entries[k];
        if (p.x >= width || p.y >= height || !e.corrects) continue;  // (m = 0 pads nothing)
        out.image.at(p.x, p.y) = Rgb::from(equations::with_edge_emission(RgbT<double>::from(out.image.at(p.x, p.y)), e.own, e.all));
    }
    out.primary_samples = static_cast<uint64_t>(primary_spp) * static_cast<uint64_t>(width) * static_cast<uint64_t>(height) +
                          static_cast<uint64_t>(emitter_edge_samples) * edges.pixels.size();
    return out;
}

BaselineResult render_independent(Renderer& renderer, int width, int height, uint32_t spp) {
    require_samples(spp, "independent sampling");
    require_memory(width, height, false);
    return uniform_per_pixel(renderer, width, height, spp, SampleStream::per_pixel);
}

BaselineResult render_adaptive(Renderer& renderer, int width, int height, uint32_t spp,
                               const RgbT<double>& thresholds) {
    require_samples(spp, "adaptive sampling");
    require_memory(width, height, true);
    const Lattice lattice(width, height, 0);
    const std::vector<Pixel> pixels = lattice.lattice_points(0);
    const uint32_t initial = std::clamp<uint32_t>(spp / 2, 2, spp);
    std::vector<PixelAccumulator> acc(pixels.size());
    accumulate(renderer, lattice, pixels, 0, initial, SampleStream::per_pixel, acc);

    std::vector<Pixel> refine;
    std::vector<size_t> refine_index;
    for (size_t k = 0; k < pixels.size(); ++k) {
        bool high_contrast = false;
        for (int c = 0; c < kChannels; ++c) high_contrast |= contrast(acc[k].min[c], acc[k].max[c]) > thresholds[c];
        if (high_contrast) {
            refine.push_back(pixels[k]);
            refine_index.push_back(k);
        }
    }
    const uint64_t budget = static_cast<uint64_t>(spp) * pixels.size();
    const uint64_t spent = static_cast<uint64_t>(initial) * pixels.size();
    if (!refine.empty() && budget > spent) {
        const uint64_t extra = (budget - spent) / refine.size();
        if (extra > 0) {
            std::vector<PixelAccumulator> refined(refine.size());
            for (size_t r = 0; r < refine.size(); ++r) refined[r] = acc[refine_index[r]];
            const uint64_t end = std::min<uint64_t>(initial + extra, uint64_t{1} << 31);
            accumulate(renderer, lattice, refine, initial, static_cast<uint32_t>(end), SampleStream::per_pixel,
                       refined);
            for (size_t r = 0; r < refine.size(); ++r) acc[refine_index[r]] = refined[r];
        }
    }
    BaselineResult out{Image(width, height), 0, refine.size()};
    for (size_t k = 0; k < pixels.size(); ++k) {
        out.image.at(pixels[k].x, pixels[k].y) = mean_of(acc[k]);
        out.shaded_samples += acc[k].count;
    }
    return out;
}

}  // namespace hab

// ALGORITHM.md §9: per-pixel aggregates of the primary passes and the Z pyramid.
#include "hw_model/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hab {

Vec3 normalized(const Vec3& v) {
    const float length = std::sqrt(dot(v, v));
    if (!(length > 0.0f)) return Vec3{};
    return Vec3{v[0] / length, v[1] / length, v[2] / length};
}

void PixelGeometryAccumulator::add(const PrimarySample& s) {
    id = count == 0 ? s.object : merged_id(id, s.object);
    if (s.hit()) {
        zmin = std::min(zmin, s.depth);
        zmax = std::max(zmax, s.depth);
        iz_sum += 1.0f / s.depth;
        for (size_t a = 0; a < 3; ++a) normal_sum[a] += s.normal[a];
    } else {
        zmax = std::numeric_limits<float>::infinity();
    }
    for (int c = 0; c < kChannels; ++c) {
        albedo_sum[c] += s.albedo[c];
        emission_sum[c] += s.emission[c];
    }
    if (s.emission[0] > 0.0f || s.emission[1] > 0.0f || s.emission[2] > 0.0f) ++emitter_samples;
    ++count;
}

PixelGeometry PixelGeometryAccumulator::finish() const {
    PixelGeometry g;
    g.samples = count;
    g.emitter_samples = emitter_samples;
    g.id = id;
    if (count == 0) return g;
    g.zmin = zmin;
    g.zmax = zmax;
    const float n = static_cast<float>(count);
    g.iz = iz_sum / n;
    g.normal = normalized(normal_sum);
    for (int c = 0; c < kChannels; ++c) {
        g.albedo[c] = albedo_sum[c] / n;
        g.emission[c] = emission_sum[c] / n;
    }
    return g;
}

PixelGeometry pixel_geometry(const PrimarySample* samples, uint32_t count) {
    PixelGeometryAccumulator a;
    for (uint32_t i = 0; i < count; ++i) a.add(samples[i]);
    return a.finish();
}

namespace {

float inverse_depth(float z) { return std::isinf(z) ? 0.0f : 1.0f / z; }

bool any_hit(const Vec3& nsum) { return nsum[0] != 0.0f || nsum[1] != 0.0f || nsum[2] != 0.0f; }

}  // namespace

ZAggregate aggregate_pixels(const PixelGeometry* const* pixels, int count) {
    ZAggregate z;
    for (int k = 0; k < count; ++k) {
        const PixelGeometry& g = *pixels[k];
        const float lo = inverse_depth(g.zmax), hi = inverse_depth(g.zmin);
        z.izmin = k == 0 ? lo : std::min(z.izmin, lo);
        z.izmax = k == 0 ? hi : std::max(z.izmax, hi);
        z.id = k == 0 ? g.id : merged_id(z.id, g.id);
        for (int a = 0; a < 3; ++a) z.nsum[static_cast<size_t>(a)] += g.normal[static_cast<size_t>(a)];
    }
    const Vec3 axis = normalized(z.nsum);
    for (int k = 0; k < count; ++k) {
        const PixelGeometry& g = *pixels[k];
        if (any_hit(g.normal)) z.nmin = std::min(z.nmin, dot(g.normal, axis));
    }
    return z;
}

ZAggregate combine_z_children(const ZAggregate* const* children, int count) {
    ZAggregate z;
    for (int k = 0; k < count; ++k) {
        const ZAggregate& c = *children[k];
        z.izmin = k == 0 ? c.izmin : std::min(z.izmin, c.izmin);
        z.izmax = k == 0 ? c.izmax : std::max(z.izmax, c.izmax);
        z.id = k == 0 ? c.id : merged_id(z.id, c.id);
        for (int a = 0; a < 3; ++a) z.nsum[static_cast<size_t>(a)] += c.nsum[static_cast<size_t>(a)];
    }
    // A normal of child c is within acos(nmin_c) of c's axis, which is within
    // acos(axis_c · axis) of the parent's axis: their sum bounds its angle to the parent's axis.
    const Vec3 axis = normalized(z.nsum);
    const float pi = std::numbers::pi_v<float>;
    for (int k = 0; k < count; ++k) {
        const ZAggregate& c = *children[k];
        if (!any_hit(c.nsum)) continue;
        const float spread = std::acos(std::clamp(c.nmin, -1.0f, 1.0f));
        const float tilt = std::acos(std::clamp(dot(normalized(c.nsum), axis), -1.0f, 1.0f));
        z.nmin = std::min(z.nmin, std::cos(std::min(spread + tilt, pi)));
    }
    return z;
}

namespace {

// The offsets ±h along an axis of the padded image, or 0 alone when that axis is one pixel.
int axis_offsets(int extent, int h, int out[2]) {
    if (extent == 1) {
        out[0] = 0;
        return 1;
    }
    out[0] = -h;
    out[1] = h;
    return 2;
}

}  // namespace

int z_children(const Lattice& lattice, Pixel p, int level, Pixel out[4]) {
    const int h = lattice.stride(level) / 2;
    int dx[2], dy[2];
    const int nx = axis_offsets(lattice.padded_width(), h, dx);
    const int ny = axis_offsets(lattice.padded_height(), h, dy);
    int count = 0;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const Pixel c{p.x + dx[i], p.y + dy[j]};
            if (lattice.contains(c)) out[count++] = c;
        }
    }
    return count;
}

void support_corners(const Lattice& lattice, Pixel p, int level, Pixel out[4]) {
    const int s = lattice.stride(level);
    const int x0 = std::max(0, p.x - s), x1 = std::min(lattice.padded_width() - 1, p.x + s);
    const int y0 = std::max(0, p.y - s), y1 = std::min(lattice.padded_height() - 1, p.y + s);
    out[0] = {x0, y0};
    out[1] = {x1, y0};
    out[2] = {x0, y1};
    out[3] = {x1, y1};
}

ZAggregate z_aggregate(const Lattice& lattice, const std::vector<PixelGeometry>& pixels, const ZPyramid& z, Pixel p,
                       int level) {
    const int m = lattice.levels();
    if (level == m) {  // the 3x3 pixels of the support, raster order
        const int w = lattice.padded_width(), h = lattice.padded_height();
        const PixelGeometry* support[9];
        int count = 0;
        for (int yy = std::max(0, p.y - 1); yy <= std::min(h - 1, p.y + 1); ++yy) {
            for (int xx = std::max(0, p.x - 1); xx <= std::min(w - 1, p.x + 1); ++xx) {
                support[count++] = &pixels[lattice.padded_index({xx, yy})];
            }
        }
        return aggregate_pixels(support, count);
    }
    Pixel child[4];
    const int count = z_children(lattice, p, level, child);
    const ZAggregate* children[4];
    for (int k = 0; k < count; ++k) children[k] = &z.at(lattice, child[k], level + 1);
    return combine_z_children(children, count);
}

ZPyramid build_z_pyramid(const Lattice& lattice, const std::vector<PixelGeometry>& pixels) {
    if (pixels.size() != static_cast<size_t>(lattice.padded_pixels())) {
        throw std::invalid_argument("the Z pyramid needs the geometry of every padded pixel");
    }
    const int m = lattice.levels();
    ZPyramid z;
    z.levels.resize(static_cast<size_t>(m) + 1);
    for (int l = m; l >= 1; --l) {
        z.levels[static_cast<size_t>(l)].resize(static_cast<size_t>(lattice.points(l)));
        for (const Pixel& p : lattice.new_points(l)) z.levels[static_cast<size_t>(l)][lattice.level_index(p, l)] =
            z_aggregate(lattice, pixels, z, p, l);
    }
    return z;
}

std::vector<PixelGeometry> render_primary_passes(Renderer& renderer, const Lattice& lattice, uint32_t n_g,
                                                 SampleStream stream) {
    require_primary_passes(renderer.scene());
    if (n_g < 1) throw std::invalid_argument("primary passes: N_g must be at least 1");
    const size_t pixels = static_cast<size_t>(lattice.padded_pixels());
    std::vector<PixelGeometryAccumulator> accumulators(pixels);
    // Requests of about 2^18 entries (12 MiB of hits): one result, reused, stays in memory
    // already touched (a 46 MiB result for 16 samples at 256x256 spent 27 ms in page faults).
    constexpr size_t kMaxEntries = size_t{1} << 18;
    const uint32_t per_batch = static_cast<uint32_t>(std::clamp<size_t>(kMaxEntries / pixels, 1, n_g));
    PrimaryResult result;
    for (uint32_t a = 0; a < n_g; a += per_batch) {
        const uint32_t b = std::min(n_g, a + per_batch);
        renderer.primary(lattice, ShadeRequest{a, b, PixelSet::lattice_level(lattice.levels()), stream, false}, result);
        for (size_t k = 0; k < result.pixels.size(); ++k) {
            PixelGeometryAccumulator& acc = accumulators[lattice.padded_index(result.pixels[k])];
            for (uint32_t i = a; i < b; ++i) acc.add(result.hits[result.index(k, i)]);
        }
    }
    std::vector<PixelGeometry> out(pixels);
    for (size_t k = 0; k < pixels; ++k) out[k] = accumulators[k].finish();
    return out;
}

bool is_emitter_edge(const Lattice& lattice, const std::vector<PixelGeometry>& pixels, Pixel p) {
    if (pixels[lattice.padded_index(p)].only_emitters()) return false;
    for (int y = std::max(0, p.y - 1); y <= std::min(lattice.padded_height() - 1, p.y + 1); ++y) {
        for (int x = std::max(0, p.x - 1); x <= std::min(lattice.padded_width() - 1, p.x + 1); ++x) {
            if (pixels[lattice.padded_index({x, y})].emitter_samples > 0) return true;
        }
    }
    return false;
}

std::vector<Pixel> emitter_edge_pixels(const Lattice& lattice, const std::vector<PixelGeometry>& pixels) {
    std::vector<Pixel> out;
    for (int y = 0; y < lattice.padded_height(); ++y) {
        for (int x = 0; x < lattice.padded_width(); ++x) {
            if (is_emitter_edge(lattice, pixels, {x, y})) out.push_back({x, y});
        }
    }
    return out;
}

std::vector<uint8_t> emitter_pixels(Renderer& renderer, int width, int height, uint32_t samples) {
    if (!renderer.scene().primary_passes) return {};
    const Lattice lattice(width, height, 0);
    const std::vector<PixelGeometry> pixels = render_primary_passes(renderer, lattice, samples);
    std::vector<uint8_t> mask(static_cast<size_t>(width) * static_cast<size_t>(height));
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            mask[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)] =
                pixels[lattice.padded_index({x, y})].only_emitters() ? 1 : 0;
        }
    }
    return mask;
}

}  // namespace hab

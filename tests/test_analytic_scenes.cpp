// The analytic CPU scenes ("scanline", "softshadow"): the registry, the renderer contract,
// the radiance bound, and the features each scene promises (shadows, edges, texture, a smooth
// region), checked against the scene geometry and an independent quadrature.
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "hw_model/lattice.hpp"
#include "hw_model/renderer.hpp"
#include "hw_model/sampler.hpp"
#include "raster/analytic_geometry.hpp"
#include "raster/analytic_scenes.hpp"

using namespace hab;
namespace an = hab::analytic;

namespace {

constexpr std::array<const char*, 2> kSceneNames{"scanline", "softshadow"};
constexpr std::array<SamplerKind, 3> kKinds{SamplerKind::random, SamplerKind::halton, SamplerKind::sobol};
// The default per-channel contrast thresholds T of ALGORITHM.md §5; criterion 3 uses 2·T.
constexpr std::array<double, 3> kT{0.4, 0.3, 0.6};

std::shared_ptr<const Sampler> sampler(SamplerKind kind, uint64_t seed = 7, int dims = 4) {
    return std::shared_ptr<const Sampler>(make_sampler(kind, seed, dims));
}

ShadeResult shade(Renderer& r, const Lattice& lat, PixelSet set, uint32_t first, uint32_t end,
                  SampleStream stream = SampleStream::shared) {
    ShadeRequest req;
    req.first_sample = first;
    req.end_sample = end;
    req.pixels = std::move(set);
    req.stream = stream;
    ShadeResult out;
    r.shade(lat, req, out);
    return out;
}

double contrast(double a, double b) { return a + b > 0.0 ? std::abs(a - b) / (a + b) : 0.0; }

const an::SceneGeometry& geometry(const std::string& name) {
    return name == "scanline" ? an::scanline_geometry() : an::softshadow_geometry();
}

const an::Box& box_named(const an::SceneGeometry& g, const std::string& name) {
    for (const auto& b : g.boxes) {
        if (b.name == name) return b;
    }
    throw std::logic_error("no box " + name);
}

// Per-pixel statistics over samples [0, n) of a W x H image (no padding: m = 0).
struct PixelStats {
    std::array<double, 3> mean{}, min{}, max{};
    int zero_samples = 0;     // samples black in every channel
    int nonzero_samples = 0;  // samples positive in every channel
};

std::vector<PixelStats> pixel_stats(Renderer& r, int w, int h, uint32_t n) {
    const Lattice lat(w, h, 0);
    const ShadeResult res = shade(r, lat, PixelSet::lattice_level(0), 0, n);
    std::vector<PixelStats> out(res.pixels.size());
    for (size_t k = 0; k < res.pixels.size(); ++k) {
        PixelStats& s = out[k];
        s.min = {1e300, 1e300, 1e300};
        s.max = {-1e300, -1e300, -1e300};
        for (uint32_t i = 0; i < n; ++i) {
            const Rgb v = res.radiance[res.index(k, i)];
            bool all_zero = true, all_positive = true;
            for (int c = 0; c < 3; ++c) {
                const double x = v[c];
                s.mean[static_cast<size_t>(c)] += x / n;
                s.min[static_cast<size_t>(c)] = std::min(s.min[static_cast<size_t>(c)], x);
                s.max[static_cast<size_t>(c)] = std::max(s.max[static_cast<size_t>(c)], x);
                all_zero = all_zero && x == 0.0;
                all_positive = all_positive && x > 0.0;
            }
            s.zero_samples += all_zero ? 1 : 0;
            s.nonzero_samples += all_positive ? 1 : 0;
        }
    }
    return out;
}

// The scene-unit footprint of pixel (x, y) of a W x H image, by the camera maps the scenes
// promise: X = film_x / W for both; Y = film_y / H for softshadow, Y = 0.5 + (film_y - H/2) / W
// (square pixels, a strip centred on Y = 0.5) for scanline.
an::Rect footprint(const std::string& scene, int w, int h, int x, int y) {
    const double W = w, H = h;
    if (scene == "scanline") {
        return {x / W, 0.5 + (y - H / 2) / W, (x + 1) / W, 0.5 + (y + 1 - H / 2) / W};
    }
    return {x / W, y / H, (x + 1) / W, (y + 1) / H};
}

bool inside(const an::Rect& inner, const an::Rect& outer) {
    return inner.x0 >= outer.x0 && inner.x1 <= outer.x1 && inner.y0 >= outer.y0 && inner.y1 <= outer.y1;
}

bool overlaps(const an::Rect& a, const an::Rect& b) {
    return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

bool under_a_box(const an::SceneGeometry& g, const an::Rect& r) {
    return std::any_of(g.boxes.begin(), g.boxes.end(), [&](const an::Box& b) { return overlaps(r, b.footprint); });
}

// The ground shadow of a plate at height z (footprint [f0, f1] on one axis) from a light
// spanning [l0, l1] at height hl: a ground point P is blocked by the light point Q exactly when
// (1 - k)·P + k·Q lies in [f0, f1], k = z / hl. For a rectangular plate and a square light the
// two axes are independent, so the umbra is the product of the two intervals.
struct Interval {
    double lo, hi;
};
Interval umbra(double f0, double f1, double l0, double l1, double k) {
    return {(f0 - k * l0) / (1 - k), (f1 - k * l1) / (1 - k)};  // blocked for every Q
}
Interval shadow(double f0, double f1, double l0, double l1, double k) {
    return {(f0 - k * l1) / (1 - k), (f1 - k * l0) / (1 - k)};  // blocked for some Q
}

// (1/pixel area) ∫_pixel ∫_light albedo/π · L_e · cos θ cos θ' / r² dA dfilm for a surface at
// height z with constant albedo, the whole light visible: a midpoint rule of nf² film points
// and nl² light points. The integrand is smooth (analytic) on the domain, so the rule's error
// is O(h²) per axis: for h = 0.3 / 96 over the light (the kernel's relative second derivative is
// at most about 12 per square scene unit) that is below 1e-5 relative, and over a pixel of at
// most 1/30 scene units split 8 ways it is smaller still.
double quadrature(const an::SceneGeometry& g, const an::Rect& pixel, double z, double albedo, int nf = 8,
                  int nl = 96) {
    const an::SquareLight& L = g.light;
    double sum = 0.0;
    for (int fy = 0; fy < nf; ++fy) {
        for (int fx = 0; fx < nf; ++fx) {
            const double px = pixel.x0 + (fx + 0.5) / nf * (pixel.x1 - pixel.x0);
            const double py = pixel.y0 + (fy + 0.5) / nf * (pixel.y1 - pixel.y0);
            for (int ly = 0; ly < nl; ++ly) {
                for (int lx = 0; lx < nl; ++lx) {
                    const double qx = L.x0 + (lx + 0.5) / nl * L.size;
                    const double qy = L.y0 + (ly + 0.5) / nl * L.size;
                    const double dz = L.height - z;
                    const double r2 = (qx - px) * (qx - px) + (qy - py) * (qy - py) + dz * dz;
                    const double cos_surface = dz / std::sqrt(r2), cos_light = dz / std::sqrt(r2);
                    sum += cos_surface * cos_light / r2;
                }
            }
        }
    }
    const double light_cell = L.area() / (static_cast<double>(nl) * nl);
    return albedo / std::numbers::pi * g.emission * sum * light_cell / (static_cast<double>(nf) * nf);
}

}  // namespace

TEST_CASE("the registry lists scanline and softshadow with their scene info", "[scenes][registry]") {
    const auto& scenes = analytic_scenes();
    REQUIRE(scenes.size() == 2);
    CHECK(scenes[0].info.name == "scanline");
    CHECK(scenes[1].info.name == "softshadow");
    CHECK(scenes[0].info.default_width == 257);
    CHECK(scenes[0].info.default_height == 1);
    CHECK(scenes[1].info.default_width == 128);
    CHECK(scenes[1].info.default_height == 128);
    for (const auto& e : scenes) {
        CHECK(e.info.sample_dimensions == 4);
        CHECK(e.info.radiance_bound == 1.0f);
        CHECK_FALSE(e.info.description.empty());
        CHECK(e.smooth_region != nullptr);
        CHECK(&find_analytic_scene(e.info.name) == &e);
        const auto r = make_analytic_scene(e.info.name, sampler(SamplerKind::sobol));
        CHECK(r->scene().name == e.info.name);
        CHECK(r->scene().sample_dimensions == e.info.sample_dimensions);
    }
}

TEST_CASE("an unknown scene name throws, listing the known scenes", "[scenes][registry]") {
    const std::string expected = "unknown scene 'teapot' (known: scanline, softshadow)";
    CHECK_THROWS_AS(find_analytic_scene("teapot"), std::invalid_argument);
    CHECK_THROWS_WITH(find_analytic_scene("teapot"), expected);
    CHECK_THROWS_WITH(make_analytic_scene("teapot", sampler(SamplerKind::sobol)), expected);
    CHECK_THROWS_AS(find_analytic_scene(""), std::invalid_argument);
    CHECK_THROWS_AS(find_analytic_scene("Scanline"), std::invalid_argument);
}

TEST_CASE("a sampler with the wrong dimension count is rejected", "[scenes][registry]") {
    for (const char* name : kSceneNames) {
        INFO(name);
        for (int dims : {1, 2, 3, 5, 8}) {
            INFO(dims << " dimensions");
            CHECK_THROWS_AS(make_analytic_scene(name, sampler(SamplerKind::halton, 1, dims)), std::invalid_argument);
        }
        CHECK_THROWS_AS(make_analytic_scene(name, nullptr), std::invalid_argument);
        CHECK_NOTHROW(make_analytic_scene(name, sampler(SamplerKind::halton, 1, 4)));
    }
}

TEST_CASE("radiance is finite and within [0, bound] and depth is finite on every pixel of padded lattices",
          "[scenes][bound]") {
    struct Size {
        int w, h, m;
    };
    for (const char* name : kSceneNames) {
        const auto& entry = find_analytic_scene(name);
        const auto& g = geometry(name);
        const std::vector<Size> sizes = {{entry.info.default_width, entry.info.default_height, 3},
                                         {1, 1, 0},
                                         {1, 1, 2},
                                         {1, 9, 3},
                                         {9, 1, 3},
                                         {37, 5, 3},
                                         {50, 33, 4}};
        for (SamplerKind kind : kKinds) {
            auto r = make_analytic_scene(name, sampler(kind, 11));
            for (const Size& s : sizes) {
                INFO(name << " " << s.w << "x" << s.h << " m=" << s.m << " " << to_string(kind));
                const Lattice lat(s.w, s.h, s.m);
                for (SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
                    const ShadeResult res = shade(*r, lat, PixelSet::lattice_level(s.m), 0, 48, stream);
                    REQUIRE(res.pixels.size() == static_cast<size_t>(lat.padded_pixels()));
                    size_t bad_radiance = 0, bad_depth = 0;
                    double largest = 0.0;
                    for (size_t e = 0; e < res.radiance.size(); ++e) {
                        const Rgb v = res.radiance[e];
                        for (int c = 0; c < 3; ++c) {
                            if (!std::isfinite(v[c]) || v[c] < 0.0f || v[c] > entry.info.radiance_bound) ++bad_radiance;
                            largest = std::max(largest, static_cast<double>(v[c]));
                        }
                        const float d = res.depth[e];
                        if (!std::isfinite(d) || d <= 0.0f || d > static_cast<float>(g.camera_height)) ++bad_depth;
                    }
                    CHECK(bad_radiance == 0);
                    CHECK(bad_depth == 0);
                    CHECK(largest > 0.0);
                }
            }
        }
    }
}

TEST_CASE("the emission is the largest that keeps every surface within the bound", "[scenes][bound]") {
    // Independently of bounded_emission: a sample directly beneath a light point on the most
    // constraining surface reaches margin · bound, so L_e · A / π · max(albedo / dz²) must be it.
    for (const char* name : kSceneNames) {
        INFO(name);
        const auto& g = geometry(name);
        double worst = g.max_ground_albedo / (g.light.height * g.light.height);
        for (const auto& b : g.boxes) {
            const double a = std::max({b.albedo[0], b.albedo[1], b.albedo[2]});
            worst = std::max(worst, a / ((g.light.height - b.z1) * (g.light.height - b.z1)));
        }
        const double peak = g.emission * g.light.area() / std::numbers::pi * worst;
        CHECK(peak <= an::kRadianceBound);
        CHECK(peak == Approx(an::kEmissionMargin * an::kRadianceBound).epsilon(1e-12));
        CHECK(g.camera_height >= g.light.height);
    }
}

TEST_CASE("two renderers with the same sampler give identical results", "[scenes][determinism]") {
    for (const char* name : kSceneNames) {
        INFO(name);
        const auto s = sampler(SamplerKind::sobol, 5);
        auto a = make_analytic_scene(name, s);
        auto b = make_analytic_scene(name, s);
        auto other = make_analytic_scene(name, sampler(SamplerKind::sobol, 6));
        const Lattice lat(23, 11, 2);
        for (SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
            const ShadeResult ra = shade(*a, lat, PixelSet::lattice_level(2), 3, 40, stream);
            const ShadeResult rb = shade(*b, lat, PixelSet::lattice_level(2), 3, 40, stream);
            const ShadeResult ro = shade(*other, lat, PixelSet::lattice_level(2), 3, 40, stream);
            CHECK(ra.pixels == rb.pixels);
            CHECK(ra.radiance == rb.radiance);
            CHECK(ra.depth == rb.depth);
            CHECK(ra.radiance != ro.radiance);  // the results do depend on the samples
        }
    }
}

TEST_CASE("a level, a pixel list and a sample sub-range equal the same entries of the full pass",
          "[scenes][contract]") {
    struct Case {
        const char* scene;
        int w, h, m;
    };
    for (const Case& c : {Case{"scanline", 45, 1, 3}, Case{"scanline", 45, 3, 2}, Case{"softshadow", 37, 21, 3},
                          Case{"softshadow", 16, 16, 4}}) {
        auto r = make_analytic_scene(c.scene, sampler(SamplerKind::halton, 3));
        const Lattice lat(c.w, c.h, c.m);
        for (SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
            INFO(c.scene << " " << c.w << "x" << c.h << " m=" << c.m << " stream " << static_cast<int>(stream));
            constexpr uint32_t n = 24;
            const ShadeResult full = shade(*r, lat, PixelSet::lattice_level(c.m), 0, n, stream);
            // The full level is raster order over the padded image.
            const auto at = [&](Pixel p) { return lat.padded_index(p); };
            for (int l = 0; l < c.m; ++l) {
                const ShadeResult part = shade(*r, lat, PixelSet::lattice_level(l), 0, n, stream);
                REQUIRE(part.pixels == lat.lattice_points(l));
                size_t mismatches = 0;
                for (size_t k = 0; k < part.pixels.size(); ++k) {
                    for (uint32_t i = 0; i < n; ++i) {
                        const size_t f = full.index(at(part.pixels[k]), i);
                        if (!(part.radiance[part.index(k, i)] == full.radiance[f]) ||
                            part.depth[part.index(k, i)] != full.depth[f]) {
                            ++mismatches;
                        }
                    }
                }
                CHECK(mismatches == 0);
            }
            // An unordered list with a repeat and the far padded corner.
            const std::vector<Pixel> list = {{lat.padded_width() - 1, lat.padded_height() - 1},
                                             {0, 0},
                                             {c.w / 2, c.h / 2},
                                             {1, 0},
                                             {0, 0},
                                             {lat.padded_width() - 1, 0}};
            const ShadeResult part = shade(*r, lat, PixelSet::list(list), 5, 17, stream);
            REQUIRE(part.pixels == list);
            size_t mismatches = 0;
            for (size_t k = 0; k < list.size(); ++k) {
                for (uint32_t i = 5; i < 17; ++i) {
                    const size_t f = full.index(at(list[k]), i);
                    if (!(part.radiance[part.index(k, i)] == full.radiance[f]) || part.depth[part.index(k, i)] != full.depth[f]) {
                        ++mismatches;
                    }
                }
            }
            CHECK(mismatches == 0);
        }
    }
}

TEST_CASE("padded pixels are rendered through the widened frustum", "[scenes][padding]") {
    struct Case {
        const char* scene;
        int w, h;
    };
    for (const Case& c : {Case{"scanline", 200, 1}, Case{"softshadow", 100, 100}}) {
        INFO(c.scene);
        auto r = make_analytic_scene(c.scene, sampler(SamplerKind::sobol, 9));
        const Lattice small(c.w, c.h, 4), large(c.w, c.h, 5);
        REQUIRE(small.padded_width() > c.w);
        REQUIRE(large.padded_width() > small.padded_width());
        constexpr uint32_t n = 16;
        const ShadeResult a = shade(*r, small, PixelSet::lattice_level(4), 0, n);
        const ShadeResult b = shade(*r, large, PixelSet::lattice_level(5), 0, n);
        // The same pixel is the same view ray whatever the padding, and the padding is not black.
        size_t padded = 0, lit = 0, mismatches = 0;
        for (size_t k = 0; k < a.pixels.size(); ++k) {
            const Pixel p = a.pixels[k];
            if (p.x < c.w && p.y < c.h) continue;
            ++padded;
            double sum = 0.0;
            for (uint32_t i = 0; i < n; ++i) {
                const Rgb va = a.radiance[a.index(k, i)];
                const Rgb vb = b.radiance[b.index(large.padded_index(p), i)];
                if (!(va == vb) || a.depth[a.index(k, i)] != b.depth[b.index(large.padded_index(p), i)]) ++mismatches;
                sum += va[0] + va[1] + va[2];
            }
            lit += sum > 0.0 ? 1 : 0;
        }
        REQUIRE(padded > 0);
        CHECK(mismatches == 0);
        // The shadows cover a small part of the scene beyond the image: most padded pixels are lit.
        CHECK(lit * 2 > padded);
    }
}

TEST_CASE("padded pixels continue the camera map: the light falls off further out, sample by sample",
          "[scenes][padding]") {
    // Beyond the image (X >= 1, or Y >= 1 in 2D) the ground is plain, past every light point:
    // with the same sample t_i, one pixel further out is one pixel further from every light
    // point, so wherever both samples are lit the outer one is strictly darker. A map that
    // clamped or repeated the edge would give equal values; black padding would give no lit pairs.
    struct Case {
        const char* scene;
        int w, h, m;
    };
    for (const Case& c : {Case{"scanline", 200, 1, 4}, Case{"scanline", 200, 3, 3}, Case{"softshadow", 100, 100, 4}}) {
        INFO(c.scene << " " << c.w << "x" << c.h);
        const auto& g = geometry(c.scene);
        auto r = make_analytic_scene(c.scene, sampler(SamplerKind::sobol, 13));
        const Lattice lat(c.w, c.h, c.m);
        REQUIRE(lat.padded_width() > c.w);
        constexpr uint32_t n = 16;
        const ShadeResult res = shade(*r, lat, PixelSet::lattice_level(c.m), 0, n);
        const auto entry_at = [&](int x, int y, uint32_t i) { return res.index(lat.padded_index({x, y}), i); };
        int lit_pairs = 0, not_darker = 0, not_ground = 0;
        const auto compare = [&](Pixel inner, Pixel outer) {
            for (uint32_t i = 0; i < n; ++i) {
                const size_t a = entry_at(inner.x, inner.y, i), b = entry_at(outer.x, outer.y, i);
                not_ground += res.depth[b] == static_cast<float>(g.camera_height) ? 0 : 1;
                if (res.radiance[a][1] > 0.0f && res.radiance[b][1] > 0.0f) {
                    ++lit_pairs;
                    not_darker += res.radiance[b][1] < res.radiance[a][1] ? 0 : 1;
                }
            }
        };
        int pairs = 0;
        for (int y = 0; y < c.h; ++y) {
            for (int x = c.w - 1; x + 1 < lat.padded_width(); ++x, ++pairs) compare({x, y}, {x + 1, y});
        }
        if (lat.padded_height() > c.h && std::string(c.scene) == "softshadow") {
            // Downwards past the last row: Y >= 1 lies beyond the light's far edge in Y, so one
            // row further down is further from every light point, in every column.
            for (int x = 0; x < c.w; ++x) {
                for (int y = c.h - 1; y + 1 < lat.padded_height(); ++y, ++pairs) compare({x, y}, {x, y + 1});
            }
        }
        REQUIRE(pairs > 0);
        CHECK(not_ground == 0);
        CHECK(not_darker == 0);
        CHECK(lit_pairs * 2 > pairs * static_cast<int>(n));
    }
}

TEST_CASE("shadow rays agree with a brute-force march through the occluders", "[scenes][visibility]") {
    // For samples around every occluder, the renderer's black/lit verdict must match an
    // independent test: march the segment from the surface point to the light point in steps
    // shorter than delta, and cross each plate's plane directly. A march point inside a box (or
    // a plate crossing inside its footprint shrunk by delta) proves occlusion; no march point
    // within delta of any box (and every plate crossing outside its footprint grown by delta)
    // proves visibility; anything else grazes an edge and is skipped.
    const auto& g = an::softshadow_geometry();
    const int w = 128, h = 128;
    const auto s = sampler(SamplerKind::random, 77);
    auto r = make_analytic_scene("softshadow", s);
    const Lattice lat(w, h, 0);
    constexpr uint32_t n = 24;
    constexpr double delta = 1e-3;
    constexpr int steps = 4096;  // segments are shorter than 1.6, so steps are shorter than 4e-4 < delta
    std::vector<Pixel> pixels;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const an::Rect f = footprint("softshadow", w, h, x, y);
            const bool near = std::any_of(g.boxes.begin(), g.boxes.end(), [&](const an::Box& b) {
                return overlaps(f, {b.footprint.x0 - 0.15, b.footprint.y0 - 0.15, b.footprint.x1 + 0.15, b.footprint.y1 + 0.15});
            });
            if (near && (x + 2 * y) % 3 == 0) pixels.push_back({x, y});
        }
    }
    const ShadeResult res = shade(*r, lat, PixelSet::list(pixels), 0, n);
    int checked = 0, skipped = 0, mismatches = 0, wall_only = 0;
    for (size_t k = 0; k < pixels.size(); ++k) {
        for (uint32_t i = 0; i < n; ++i) {
            const double px = (pixels[k].x + static_cast<double>(s->sample(i, 0))) / w;
            const double py = (pixels[k].y + static_cast<double>(s->sample(i, 1))) / h;
            const double qx = g.light.x0 + s->sample(i, 2) * g.light.size;
            const double qy = g.light.y0 + s->sample(i, 3) * g.light.size;
            const double qz = g.light.height;
            double pz = 0.0;  // the highest top above (px, py)
            for (const auto& b : g.boxes) {
                if (b.footprint.contains(px, py)) pz = std::max(pz, b.z1);
            }
            bool witness = false, near_miss = false, crosses_a_top = false;
            for (const auto& b : g.boxes) {
                const an::Rect& fp = b.footprint;
                if (fp.contains(px, py) && b.z1 == pz) continue;  // the top the point lies on
                const auto in = [&](double x, double y, double grow) {
                    return x > fp.x0 - grow && x < fp.x1 + grow && y > fp.y0 - grow && y < fp.y1 + grow;
                };
                if (b.z1 > pz) {  // the plane of the top, crossed on the way up
                    const double u = (b.z1 - pz) / (qz - pz);
                    const double x = px + u * (qx - px), y = py + u * (qy - py);
                    if (in(x, y, -delta)) witness = crosses_a_top = true;
                    else if (in(x, y, delta)) near_miss = true;
                }
                if (b.z1 > b.z0) {
                    for (int j = 1; j < steps; ++j) {
                        const double u = static_cast<double>(j) / steps;
                        const double x = px + u * (qx - px), y = py + u * (qy - py), z = pz + u * (qz - pz);
                        if (in(x, y, 0.0) && z > b.z0 && z < b.z1) witness = true;
                        else if (in(x, y, delta) && z > b.z0 - delta && z < b.z1 + delta) near_miss = true;
                    }
                }
            }
            if (!witness && near_miss) {
                ++skipped;
                continue;
            }
            ++checked;
            wall_only += witness && !crosses_a_top ? 1 : 0;
            const bool black = res.radiance[res.index(k, i)][1] == 0.0f;
            mismatches += black == witness ? 0 : 1;
        }
    }
    INFO(checked << " checked, " << skipped << " grazing, " << wall_only << " blocked by a box's walls only");
    CHECK(mismatches == 0);
    CHECK(skipped * 50 < checked);
    CHECK(wall_only > 0);  // the box's walls matter, not only its top
}

TEST_CASE("softshadow: the umbra is black for every light sample, lit points never are, the penumbra mixes",
          "[scenes][softshadow]") {
    const auto& entry = find_analytic_scene("softshadow");
    const auto& g = an::softshadow_geometry();
    const int w = entry.info.default_width, h = entry.info.default_height;
    const an::Box& plate = box_named(g, "high plate");
    REQUIRE(plate.z0 == plate.z1);
    const double k = plate.z1 / g.light.height;
    const Interval ux = umbra(plate.footprint.x0, plate.footprint.x1, g.light.x0, g.light.x0 + g.light.size, k);
    const Interval uy = umbra(plate.footprint.y0, plate.footprint.y1, g.light.y0, g.light.y0 + g.light.size, k);
    const Interval sx = shadow(plate.footprint.x0, plate.footprint.x1, g.light.x0, g.light.x0 + g.light.size, k);
    REQUIRE(ux.lo < ux.hi);
    REQUIRE(uy.lo < uy.hi);
    const an::Rect umbra_rect{ux.lo, uy.lo, ux.hi, uy.hi};

    for (SamplerKind kind : kKinds) {
        INFO(to_string(kind));
        auto r = make_analytic_scene("softshadow", sampler(kind, 21));
        constexpr uint32_t n = 128;
        const auto stats = pixel_stats(*r, w, h, n);
        const auto at = [&](int x, int y) -> const PixelStats& { return stats[static_cast<size_t>(y * w + x)]; };

        // Umbra: every ground pixel inside the computed umbra is black for every sample.
        int umbra_pixels = 0, umbra_lit = 0;
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                const an::Rect f = footprint("softshadow", w, h, x, y);
                if (!inside(f, umbra_rect) || under_a_box(g, f)) continue;
                ++umbra_pixels;
                umbra_lit += at(x, y).zero_samples == static_cast<int>(n) ? 0 : 1;
            }
        }
        CHECK(umbra_pixels > 0);
        CHECK(umbra_lit == 0);

        // Fully lit: the smooth region, for every sample and channel.
        const auto region = entry.smooth_region(w, h);
        REQUIRE(region.has_value());
        int dark = 0;
        for (int y = region->y0; y < region->y1; ++y) {
            for (int x = region->x0; x < region->x1; ++x) dark += at(x, y).nonzero_samples == static_cast<int>(n) ? 0 : 1;
        }
        CHECK(dark == 0);

        // Penumbra: halfway between the umbra's left edge and the shadow's, at the umbra's middle row.
        const double px = 0.5 * (sx.lo + ux.lo), py = 0.5 * (uy.lo + uy.hi);
        const int x = static_cast<int>(px * w), y = static_cast<int>(py * h);
        REQUIRE_FALSE(under_a_box(g, footprint("softshadow", w, h, x, y)));
        const PixelStats& p = at(x, y);
        CHECK(p.zero_samples > 0);
        CHECK(p.nonzero_samples > 0);
        CHECK(p.zero_samples + p.nonzero_samples == static_cast<int>(n));
    }
}

TEST_CASE("softshadow: the occluders are seen, with hard edges and a change of depth", "[scenes][softshadow]") {
    const auto& g = an::softshadow_geometry();
    const int w = 128, h = 128;
    auto r = make_analytic_scene("softshadow", sampler(SamplerKind::sobol, 2));
    const Lattice lat(w, h, 0);
    constexpr uint32_t n = 256;
    for (const an::Box& b : g.boxes) {
        INFO(b.name);
        // The pixel containing the box's left edge, at its middle row.
        const int x = static_cast<int>(std::floor(b.footprint.x0 * w));
        const int y = static_cast<int>(std::floor(b.footprint.centre_y() * h));
        const ShadeResult res = shade(*r, lat, PixelSet::list({{x, y}, {x + 1, y}, {x - 1, y}}), 0, n);
        const float ground = static_cast<float>(g.camera_height);
        const float top = static_cast<float>(g.camera_height - b.z1);
        int on_ground = 0, on_top = 0;
        for (uint32_t i = 0; i < n; ++i) {
            const float d = res.depth[res.index(0, i)];
            on_ground += d == ground ? 1 : 0;
            on_top += d == top ? 1 : 0;
            CHECK(res.depth[res.index(1, i)] == top);     // inside the footprint
            CHECK(res.depth[res.index(2, i)] == ground);  // outside it
        }
        CHECK(on_ground > 0);
        CHECK(on_top > 0);
        CHECK(on_ground + on_top == static_cast<int>(n));
    }
}

TEST_CASE("softshadow: the checkerboard has high contrast between neighbouring pixels", "[scenes][softshadow]") {
    const auto& entry = find_analytic_scene("softshadow");
    const auto& g = an::softshadow_geometry();
    const int w = entry.info.default_width, h = entry.info.default_height;
    // Checks of 2-3 pixels at the default size, in both directions.
    CHECK(an::kSoftshadowCheck * w >= 2.0);
    CHECK(an::kSoftshadowCheck * w <= 3.0);
    CHECK(an::kSoftshadowCheck * h >= 2.0);
    CHECK(an::kSoftshadowCheck * h <= 3.0);
    auto r = make_analytic_scene("softshadow", sampler(SamplerKind::sobol, 4));
    const auto stats = pixel_stats(*r, w, h, 64);
    const auto mean = [&](int x, int y) { return stats[static_cast<size_t>(y * w + x)].mean[1]; };
    const auto neighbour_contrast = [&](const PixelRect& rect, double& largest) {
        int pairs = 0, high = 0;
        largest = 0.0;
        for (int y = rect.y0; y < rect.y1; ++y) {
            for (int x = rect.x0; x < rect.x1; ++x) {
                for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
                    if (x + dx >= rect.x1 || y + dy >= rect.y1) continue;
                    const double cn = contrast(mean(x, y), mean(x + dx, y + dy));
                    ++pairs;
                    high += cn > kT[1] ? 1 : 0;
                    largest = std::max(largest, cn);
                }
            }
        }
        return pairs > 0 ? static_cast<double>(high) / pairs : 0.0;
    };
    const auto texture = an::pixels_inside(g, an::kSoftshadowTexture, w, h);
    REQUIRE(texture.has_value());
    double largest_texture = 0.0, largest_smooth = 0.0;
    const double high_texture = neighbour_contrast(*texture, largest_texture);
    const double high_smooth = neighbour_contrast(*entry.smooth_region(w, h), largest_smooth);
    // With checks of 2.56 pixels, every check holds a whole pixel next to a pixel straddling
    // the next check, so neighbouring pixels of albedo 0.05 against >= 0.4 are common.
    CHECK(largest_texture > 2 * kT[1]);
    CHECK(high_texture > 0.25);
    // The smooth region's relative falloff is at most about 2 per scene unit, 1/64 per pixel.
    CHECK(largest_smooth < kT[1] / 6);
    CHECK(high_smooth == 0.0);
}

TEST_CASE("over the smooth region the light-sample contrast stays below criterion 3's thresholds",
          "[scenes][smooth]") {
    struct Size {
        int w, h;
    };
    for (const char* name : kSceneNames) {
        const auto& entry = find_analytic_scene(name);
        const auto& g = geometry(name);
        // The scanline's strip is as wide as the image row: 257 x 3 is a thin strip; a softshadow
        // pixel of an image 3 rows high covers a third of the scene, so it gets 30 x 200 instead.
        const Size extra = std::string(name) == "scanline" ? Size{257, 3} : Size{30, 200};
        for (const Size s : {Size{entry.info.default_width, entry.info.default_height}, Size{64, 48}, Size{200, 150},
                             extra}) {
            INFO(name << " " << s.w << "x" << s.h);
            const auto region = entry.smooth_region(s.w, s.h);
            REQUIRE(region.has_value());
            CHECK(region->x0 >= 0);
            CHECK(region->y0 >= 0);
            CHECK(region->x1 <= s.w);
            CHECK(region->y1 <= s.h);
            // Large: at least a sixth of the image width, and (in 2D) a fifth of its height.
            CHECK(region->x1 - region->x0 >= s.w / 6);
            if (std::string(name) == "softshadow") CHECK(region->y1 - region->y0 >= s.h / 5);
            // Every pixel's footprint lies in the smooth part, away from every occluder.
            CHECK(inside(footprint(name, s.w, s.h, region->x0, region->y0), g.smooth));
            CHECK(inside(footprint(name, s.w, s.h, region->x1 - 1, region->y1 - 1), g.smooth));
            auto r = make_analytic_scene(name, sampler(SamplerKind::halton, 8));
            const auto stats = pixel_stats(*r, s.w, s.h, 64);
            double worst[3] = {0, 0, 0};
            int shadowed = 0;
            for (int y = region->y0; y < region->y1; ++y) {
                for (int x = region->x0; x < region->x1; ++x) {
                    const PixelStats& p = stats[static_cast<size_t>(y * s.w + x)];
                    for (int c = 0; c < 3; ++c) {
                        worst[c] = std::max(worst[c], contrast(p.min[static_cast<size_t>(c)], p.max[static_cast<size_t>(c)]));
                    }
                    shadowed += p.nonzero_samples == 64 ? 0 : 1;
                }
            }
            CHECK(shadowed == 0);
            for (int c = 0; c < 3; ++c) {
                INFO("channel " << c << " worst contrast " << worst[c]);
                CHECK(worst[c] < 2 * kT[static_cast<size_t>(c)]);
                CHECK(worst[c] > 0.0);  // the light's falloff is there, only smooth
            }
        }
    }
    // A single pixel covers the whole scene, shadows and all: no smooth region.
    CHECK_FALSE(find_analytic_scene("softshadow").smooth_region(1, 1).has_value());
    CHECK_FALSE(find_analytic_scene("scanline").smooth_region(1, 1).has_value());
}

TEST_CASE("the mean over many samples at a lit point matches a fine quadrature of the exact integral",
          "[scenes][quadrature]") {
    struct Point {
        const char* scene;
        int w, h;
        double x, y;  // scene units
    };
    const auto& ss = an::softshadow_geometry();
    const an::Box& box = box_named(ss, "box");
    const std::vector<Point> points = {
        {"softshadow", 128, 128, ss.smooth.centre_x(), ss.smooth.centre_y()},
        {"softshadow", 128, 128, ss.smooth.x0 + 0.01, ss.smooth.y1 - 0.01},
        {"softshadow", 128, 128, box.footprint.centre_x(), box.footprint.centre_y()},  // the box top
        {"softshadow", 40, 30, ss.smooth.x1 - 0.03, ss.smooth.y0 + 0.03},
        {"scanline", 257, 1, an::scanline_geometry().smooth.centre_x(), 0.5},
        {"scanline", 257, 1, 0.5 * an::kScanlineEdgeX, 0.5},  // left of the edge, albedo 0.15
    };
    for (const Point& pt : points) {
        const auto& g = geometry(pt.scene);
        const int x = static_cast<int>(pt.x * pt.w);
        const int y = pt.h == 1 ? 0 : static_cast<int>(pt.y * pt.h);
        const an::Rect f = footprint(pt.scene, pt.w, pt.h, x, y);
        // The surface under the whole pixel: the box top, or plain ground away from every
        // occluder's footprint, texture and edge; the whole light is visible from it (the box
        // top is higher than anything between it and the light, the ground points lie in the
        // smooth rectangle or left of every occluder's shadow).
        double z = 0.0;
        an::Albedo albedo{};
        if (inside(f, box.footprint) && std::string(pt.scene) == "softshadow") {
            z = box.z1;
            albedo = box.albedo;
        } else {
            REQUIRE_FALSE(under_a_box(g, f));
            albedo = g.ground_albedo(f.x0, f.y0);
            REQUIRE(albedo == g.ground_albedo(f.x1 - 1e-12, f.y1 - 1e-12));
        }
        const double unit = quadrature(g, f, z, 1.0);  // the same for every channel but the albedo
        for (SamplerKind kind : kKinds) {
            INFO(pt.scene << " " << pt.w << "x" << pt.h << " pixel (" << x << ", " << y << ") " << to_string(kind));
            auto r = make_analytic_scene(pt.scene, sampler(kind, 31));
            constexpr uint32_t n = 4096;
            const ShadeResult res = shade(*r, Lattice(pt.w, pt.h, 0), PixelSet::list({{x, y}}), 0, n);
            for (int c = 0; c < 3; ++c) {
                double sum = 0.0, sum2 = 0.0;
                for (uint32_t i = 0; i < n; ++i) {
                    const double v = res.radiance[res.index(0, i)][c];
                    sum += v;
                    sum2 += v * v;
                }
                const double mean = sum / n;
                const double sigma = std::sqrt(std::max(0.0, sum2 / n - mean * mean) * n / (n - 1));
                const double exact = unit * albedo[static_cast<size_t>(c)];
                // 5 standard errors of an n-sample Monte Carlo mean (the random sampler fails this
                // with probability below 1e-6; the low-discrepancy ones converge faster on this
                // smooth integrand), plus the quadrature's own error (< 1e-5 relative).
                const double tolerance = 5.0 * sigma / std::sqrt(static_cast<double>(n)) + 1e-5 * exact;
                INFO("channel " << c << ": mean " << mean << ", quadrature " << exact << ", tolerance " << tolerance);
                CHECK(exact > 0.0);
                CHECK(sigma > 0.0);
                CHECK(std::abs(mean - exact) <= tolerance);
            }
        }
    }
}

TEST_CASE("scanline: one row, a hard albedo step in the light, and a soft shadow", "[scenes][scanline]") {
    const auto& entry = find_analytic_scene("scanline");
    const auto& g = an::scanline_geometry();
    const int w = entry.info.default_width;
    REQUIRE(entry.info.default_height == 1);

    // Height 1 works on a padded hierarchy: H' = 1, every pixel in row 0, the line on the ground.
    auto r = make_analytic_scene("scanline", sampler(SamplerKind::sobol, 17));
    const Lattice lat(w, 1, 8);
    REQUIRE(lat.padded_height() == 1);
    const ShadeResult full = shade(*r, lat, PixelSet::lattice_level(8), 0, 32);
    REQUIRE(full.pixels.size() == static_cast<size_t>(lat.padded_width()));
    for (const Pixel& p : full.pixels) CHECK(p.y == 0);
    for (float d : full.depth) CHECK(d == static_cast<float>(g.camera_height));

    constexpr uint32_t n = 256;
    const auto stats = pixel_stats(*r, w, 1, n);
    const auto mean = [&](int x) { return stats[static_cast<size_t>(x)].mean[1]; };

    // The albedo step: pixel e straddles X = edge; its neighbours lie wholly on either side, so
    // their ratio is the albedo ratio times the irradiance ratio over two pixels (within 2%).
    const int e = static_cast<int>(std::floor(an::kScanlineEdgeX * w));
    const double albedo_ratio = an::kScanlineAlbedoRight / an::kScanlineAlbedoLeft;
    CHECK(mean(e + 1) / mean(e - 1) == Approx(albedo_ratio).epsilon(0.02));
    // It is the largest jump between adjacent pixels in the lit part left of the shadow.
    const auto& plate = box_named(g, "plate");
    const double k = plate.z1 / g.light.height;
    const Interval ux = umbra(plate.footprint.x0, plate.footprint.x1, g.light.x0, g.light.x0 + g.light.size, k);
    const Interval sx = shadow(plate.footprint.x0, plate.footprint.x1, g.light.x0, g.light.x0 + g.light.size, k);
    const int shadow_start = static_cast<int>(std::floor(sx.lo * w));
    double edge_jump = std::max(contrast(mean(e - 1), mean(e)), contrast(mean(e), mean(e + 1)));
    CHECK(edge_jump > kT[1]);
    for (int x = 0; x + 1 < shadow_start; ++x) {
        if (x == e - 1 || x == e) continue;
        INFO("pixels " << x << ", " << x + 1);
        CHECK(contrast(mean(x), mean(x + 1)) < edge_jump / 10);
    }

    // The shadow: black for every sample in the umbra, every sample lit outside the shadow,
    // a mix in the penumbrae, and darker than the lit line on either side.
    int umbra_pixels = 0;
    for (int x = 0; x < w; ++x) {
        const an::Rect f = footprint("scanline", w, 1, x, 0);
        const PixelStats& s = stats[static_cast<size_t>(x)];
        if (f.x0 >= ux.lo && f.x1 <= ux.hi) {
            ++umbra_pixels;
            CHECK(s.zero_samples == static_cast<int>(n));
        } else if (f.x1 <= sx.lo || f.x0 >= sx.hi) {
            CHECK(s.nonzero_samples == static_cast<int>(n));
        }
    }
    CHECK(umbra_pixels > 0);
    const int left_penumbra = static_cast<int>(0.5 * (sx.lo + ux.lo) * w);
    const int right_penumbra = static_cast<int>(0.5 * (ux.hi + sx.hi) * w);
    for (int x : {left_penumbra, right_penumbra}) {
        INFO("penumbra pixel " << x);
        CHECK(stats[static_cast<size_t>(x)].zero_samples > 0);
        CHECK(stats[static_cast<size_t>(x)].nonzero_samples > 0);
    }
    const int lit_left = shadow_start - 2, lit_right = static_cast<int>(std::ceil(sx.hi * w)) + 1;
    REQUIRE(lit_right < w);
    CHECK(mean(left_penumbra) < mean(lit_left));
    CHECK(mean(right_penumbra) < mean(lit_right));
    CHECK(mean(static_cast<int>(0.5 * (ux.lo + ux.hi) * w)) == 0.0);
}

TEST_CASE("scanline: a strip of several rows is the same line, thin on the ground", "[scenes][scanline]") {
    // Rows map to ground Y with square pixels, so a 257 x 5 strip spans 5/257 in Y: its rows
    // see the same albedo step and shadow, and differ only by the slow falloff in Y.
    auto r = make_analytic_scene("scanline", sampler(SamplerKind::sobol, 12));
    const int w = 257, h = 5;
    const auto stats = pixel_stats(*r, w, h, 64);
    int differing = 0;
    for (int x = 0; x < w; ++x) {
        for (int y = 1; y < h; ++y) {
            const double a = stats[static_cast<size_t>(x)].mean[1], b = stats[static_cast<size_t>(y * w + x)].mean[1];
            differing += contrast(a, b) < 0.05 ? 0 : 1;
        }
    }
    CHECK(differing == 0);
}

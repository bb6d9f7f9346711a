// The Vulkan renderer on lavapipe (or whatever device the context picks) with the Khronos
// validation layer on: every test ends by requiring that the layer reported nothing.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/vulkan_renderer.hpp"
#include "tests/vulkan_support.hpp"
#include "raster/vulkan_shaders.hpp"
#include "shaders/shared_layout.h"

namespace {

using namespace hab;
using hab::test::require_validation_clean;
using hab::test::same_bits;
using hab::test::shade;
using hab::test::test_options;

std::unique_ptr<VulkanRenderer> cornell(VulkanRendererOptions o = test_options(), uint64_t seed = 7,
                                        SamplerKind kind = SamplerKind::sobol) {
    const TriangleScene scene = make_cornell_box();
    return std::make_unique<VulkanRenderer>(scene, make_sampler(kind, seed, scene.info.sample_dimensions), o);
}

// Index of every padded pixel in a full-resolution (level m) result.
size_t full_index(const Lattice& lattice, Pixel p) { return lattice.padded_index(p); }

// The distance, in pixels, from film point (fx, fy) to the nearest projected triangle edge of
// the scene (double precision, independent of the renderer's matrices).
double edge_distance(const TriangleScene& scene, int width, int height, double fx, double fy) {
    const PinholeCamera& c = scene.camera;
    const double t = std::tan(c.fov_degrees * std::numbers::pi / 360.0);
    const double tan_x = width <= height ? t : t * width / height;
    const double tan_y = width <= height ? t * height / width : t;
    const auto film = [&](const Vec3f& p) {
        const double d[3] = {p[0] - c.eye[0], p[1] - c.eye[1], p[2] - c.eye[2]};
        const double xv = d[0] * c.right[0] + d[1] * c.right[1] + d[2] * c.right[2];
        const double yv = d[0] * c.up[0] + d[1] * c.up[1] + d[2] * c.up[2];
        const double zv = d[0] * c.forward[0] + d[1] * c.forward[1] + d[2] * c.forward[2];
        return std::array<double, 2>{(xv / (zv * tan_x) + 1.0) * width / 2.0, (-yv / (zv * tan_y) + 1.0) * height / 2.0};
    };
    double best = 1e30;
    for (const SceneTriangle& tri : scene.triangles) {
        for (int e = 0; e < 3; ++e) {
            const auto a = film(tri.p[static_cast<size_t>(e)]);
            const auto b = film(tri.p[static_cast<size_t>((e + 1) % 3)]);
            const double ex = b[0] - a[0], ey = b[1] - a[1];
            const double len2 = ex * ex + ey * ey;
            const double u = len2 > 0 ? std::clamp(((fx - a[0]) * ex + (fy - a[1]) * ey) / len2, 0.0, 1.0) : 0.0;
            best = std::min(best, std::hypot(fx - a[0] - u * ex, fy - a[1] - u * ey));
        }
    }
    return best;
}

// Compares entry (k, i) of `part` with the same pixel and sample of `full`.
struct Agreement {
    size_t compared = 0;
    size_t identical = 0;
    size_t within_tolerance = 0;  // not identical, but |Δ| <= 1e-4 (1 + |v|) and depth alike
    size_t different = 0;         // beyond that: a different surface or shadow-map texel
    double max_edge_distance_of_different = 0.0;  // pixels
    size_t different_far_from_edges = 0;
};

Agreement compare(const TriangleScene& scene, const Lattice& lattice, const Sampler& sampler, const ShadeResult& part,
                  const ShadeResult& full, double edge_epsilon) {
    Agreement a;
    for (size_t k = 0; k < part.pixels.size(); ++k) {
        const Pixel p = part.pixels[k];
        for (uint32_t i = part.first_sample; i < part.first_sample + part.sample_count; ++i) {
            const Rgb u = part.radiance[part.index(k, i)];
            const Rgb v = full.radiance[full.index(full_index(lattice, p), i)];
            const float du = part.depth[part.index(k, i)], dv = full.depth[full.index(full_index(lattice, p), i)];
            ++a.compared;
            if (u == v && du == dv) {
                ++a.identical;
                continue;
            }
            bool close = std::abs(du - dv) <= 1e-5f * (1.0f + std::abs(dv));
            for (int c = 0; c < kChannels; ++c) close = close && std::abs(u[c] - v[c]) <= 1e-4f * (1.0f + std::abs(v[c]));
            if (close) {
                ++a.within_tolerance;
                continue;
            }
            ++a.different;
            const double d = edge_distance(scene, lattice.width(), lattice.height(),
                                           static_cast<double>(p.x) + sampler.sample(i, 0),
                                           static_cast<double>(p.y) + sampler.sample(i, 1));
            a.max_edge_distance_of_different = std::max(a.max_edge_distance_of_different, d);
            if (d > edge_epsilon) ++a.different_far_from_edges;
        }
    }
    return a;
}

// Entries (k, i) of `part` whose radiance or depth bits differ from the same pixel and sample
// of the full-resolution (level m) result `full`.
size_t bit_differences(const Lattice& lattice, const ShadeResult& part, const ShadeResult& full) {
    size_t n = 0;
    for (size_t k = 0; k < part.pixels.size(); ++k) {
        const size_t f = full_index(lattice, part.pixels[k]);
        for (uint32_t i = part.first_sample; i < part.first_sample + part.sample_count; ++i) {
            const bool same = std::memcmp(&part.radiance[part.index(k, i)], &full.radiance[full.index(f, i)], sizeof(Rgb)) == 0 &&
                              std::memcmp(&part.depth[part.index(k, i)], &full.depth[full.index(f, i)], sizeof(float)) == 0;
            n += same ? 0 : 1;
        }
    }
    return n;
}

}  // namespace

TEST_CASE("vulkan: the shaders are embedded SPIR-V, an unknown one is an error naming it") {
    for (const char* name : {"scene.vert", "scene.frag", "shadow.vert", "fullscreen.vert", "raycast.frag"}) {
        const std::span<const uint32_t> words = embedded_shader(name);
        INFO(name);
        REQUIRE(words.size() > 5);
        CHECK(words[0] == 0x07230203u);  // the SPIR-V magic number
    }
    CHECK_THROWS_WITH(embedded_shader("nope.frag"), Catch::Contains("no embedded shader 'nope.frag'"));
}

TEST_CASE("vulkan context: lists devices, chooses a suitable one, validation on and silent") {
    const std::vector<VulkanDeviceInfo> devices = VulkanContext::list_devices();
    REQUIRE_FALSE(devices.empty());
    VulkanContextOptions options;
    options.validation = true;
    const VulkanContext context(options);
    CHECK(context.validation_enabled());
    CHECK(context.device_info().suitable);
    CHECK(context.device_info().api_version >= VK_API_VERSION_1_3);
    CHECK(context.validation_messages().empty());

    options.device = static_cast<int>(devices.size());
    CHECK_THROWS_WITH(VulkanContext(options), Catch::Contains("does not exist"));
}

TEST_CASE("vulkan: a lattice pass equals the same pixels of a full-resolution pass") {
    // Not bit for bit in general, and it cannot be: a lattice pass is another rasterization, of
    // a target of another resolution (lavapipe snaps vertices to 1/256 of a target pixel, i.e.
    // stride/256 of a film pixel, and interpolates depth over its own grid), so at a sample
    // near a projected edge it may find another triangle than the full-resolution pass (other
    // sizes and samples than these show it: at 33x17, stride 8, about 1% of the entries). The
    // value of a pixel given its triangle is computed from the pixel's own view ray
    // (scene.frag), the same bits in both; so the entries that differ at all are those with
    // another triangle: another surface (beyond 1e-4 relative), near an edge, or the coplanar
    // neighbour across a shared edge (within 1e-4 relative). Here (measured: every entry
    // identical) at most 0.2% may differ, within 1e-3 pixels of a projected edge.
    // (Pixel-list passes are bit-identical to the whole pass: the next test.)
    auto r = cornell();
    const TriangleScene scene = make_cornell_box();
    const auto sampler = make_sampler(SamplerKind::sobol, 7, 4);
    const Lattice lattice(40, 24, 3);  // padded 41 x 25: the widened frustum is exercised
    const uint32_t first = 3, end = 7;
    const ShadeResult full = shade(*r, lattice, PixelSet::lattice_level(lattice.levels()), first, end);
    REQUIRE(full.pixels.size() == static_cast<size_t>(lattice.padded_pixels()));
    for (int level = 0; level < lattice.levels(); ++level) {
        const ShadeResult part = shade(*r, lattice, PixelSet::lattice_level(level), first, end);
        REQUIRE(part.pixels == lattice.lattice_points(level));
        const Agreement a = compare(scene, lattice, *sampler, part, full, 1e-3);
        INFO("level " << level << ": " << a.compared << " entries, " << a.identical << " identical, "
                      << a.within_tolerance << " within tolerance, " << a.different << " different (max edge distance "
                      << a.max_edge_distance_of_different << " px)");
        CHECK(a.different_far_from_edges == 0);
        CHECK(a.different * 500 <= a.compared);
        CHECK(a.identical * 100 >= a.compared * 99);
    }
    // Padding widens the frustum: the unpadded 40x24 image's pixels are the same view rays in
    // the padded 41x25 pass.
    const Lattice unpadded(40, 24, 0);
    const ShadeResult plain = shade(*r, unpadded, PixelSet::lattice_level(0), first, end);
    const Agreement a = compare(scene, lattice, *sampler, plain, full, 1e-3);
    INFO("unpadded: " << a.compared << " entries, " << a.identical << " identical, " << a.different << " different");
    CHECK(a.compared == 40 * 24 * (end - first));
    CHECK(a.different_far_from_edges == 0);
    CHECK(a.different * 500 <= a.compared);
    require_validation_clean(*r);
}

TEST_CASE("vulkan: a pixel-list pass equals the same pixels of a full pass bit for bit, and only they are work") {
    // A pixel list is rendered as the region of its bounding box of the full-resolution pass:
    // the same projection, viewport and pass constants, scissored to the box and masked to the
    // list, so every listed pixel has the very rasterization and arithmetic of the whole pass.
    const Lattice lattice(37, 29, 2);  // padded 37 x 29
    std::mt19937 rng(5);
    std::vector<Pixel> scattered;
    for (int k = 0; k < 60; ++k) {
        scattered.push_back(Pixel{static_cast<int32_t>(rng() % static_cast<unsigned>(lattice.padded_width())),
                                  static_cast<int32_t>(rng() % static_cast<unsigned>(lattice.padded_height()))});
    }
    scattered.push_back(scattered[3]);  // a repeated pixel gets the same values twice
    std::vector<Pixel> row, column, block, corners;
    for (int x = 0; x < lattice.padded_width(); ++x) row.push_back({x, 17});
    for (int y = 0; y < lattice.padded_height(); ++y) column.push_back({23, y});
    for (int y = 9; y < 14; ++y) {
        for (int x = 30; x < 37; ++x) block.push_back({x, y});  // a full box: no mask
    }
    corners = {{36, 28}, {0, 0}, {36, 0}, {0, 28}};
    const std::vector<std::vector<Pixel>> lists = {scattered, row, column, block, corners, {{12, 13}}, {{36, 28}},
                                                   lattice.new_points(1), lattice.new_points(2)};
    for (const bool raycast : {false, true}) {
        VulkanRendererOptions o = test_options();
        o.raycast_shared_stream = raycast;
        auto r = cornell(o);
        for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
            const ShadeResult full = shade(*r, lattice, PixelSet::lattice_level(lattice.levels()), 2, 6, stream);
            for (size_t n = 0; n < lists.size(); ++n) {
                const std::vector<Pixel>& pixels = lists[n];
                const uint64_t before = r->stats().shaded_samples;
                const ShadeResult list = shade(*r, lattice, PixelSet::list(pixels), 2, 6, stream);
                CHECK(r->stats().shaded_samples - before == pixels.size() * 4);
                REQUIRE(list.pixels == pixels);
                INFO((raycast ? "ray-cast" : "raster") << (stream == SampleStream::shared ? ", shared" : ", per pixel")
                                                       << ", list " << n);
                CHECK(bit_differences(lattice, list, full) == 0);
            }
        }
        require_validation_clean(*r);
    }
    // Lists first, on a fresh renderer: its attachments only reach the far corner of the boxes
    // rendered so far (the viewport, the whole target's, extends beyond them); the full pass last.
    auto r = cornell();
    std::vector<ShadeResult> firsts;
    for (const std::vector<Pixel>& pixels : {std::vector<Pixel>{{12, 13}}, block, row, scattered}) {
        firsts.push_back(shade(*r, lattice, PixelSet::list(pixels), 2, 6));
    }
    const ShadeResult full = shade(*r, lattice, PixelSet::lattice_level(lattice.levels()), 2, 6);
    for (size_t n = 0; n < firsts.size(); ++n) {
        INFO("list " << n << " before the full pass");
        CHECK(bit_differences(lattice, firsts[n], full) == 0);
    }
    require_validation_clean(*r);
}

TEST_CASE("vulkan: a coarse level's smaller shadow cubes are exactly a renderer's at that resolution") {
    // coarse_shadow_resolution 32 under 256: stride s gets max(32, 256 / s) texels a side. A
    // coarse pass (its faces in a corner of the full-size atlas, after passes at other sizes)
    // gives the bits of a renderer whose every cube has that size; pixel lists and the
    // full-resolution level keep 256.
    VulkanRendererOptions o = test_options();
    o.coarse_shadow_resolution = 32;
    auto r = cornell(o);
    CHECK(r->shadow_resolution_of_stride(1) == 256);
    CHECK(r->shadow_resolution_of_stride(2) == 128);
    CHECK(r->shadow_resolution_of_stride(3) == 86);  // rounded up
    CHECK(r->shadow_resolution_of_stride(8) == 32);
    CHECK(r->shadow_resolution_of_stride(16) == 32);
    const Lattice lattice(64, 48, 4);  // strides 16, 8, 4, 2, 1
    const uint32_t first = 1, end = 4;
    std::map<uint32_t, uint64_t> expected_cubes;
    for (int level = lattice.levels(); level >= 0; --level) {  // the large atlas first
        const int stride = 1 << (lattice.levels() - level);
        const uint32_t res = r->shadow_resolution_of_stride(stride);
        const ShadeResult coarse = shade(*r, lattice, PixelSet::lattice_level(level), first, end);
        expected_cubes[res] += end - first;
        VulkanRendererOptions at = test_options();
        at.shadow_resolution = res;
        auto reference = cornell(at);
        const ShadeResult exact = shade(*reference, lattice, PixelSet::lattice_level(level), first, end);
        INFO("level " << level << ", faces of " << res << " texels");
        CHECK(same_bits(coarse, exact));
        require_validation_clean(*reference);
    }
    CHECK(r->stats().shadow_passes_per_resolution == expected_cubes);
    // A pixel list is of the full-resolution level: 256.
    const ShadeResult list = shade(*r, lattice, PixelSet::list({{3, 5}, {40, 30}}), first, end);
    CHECK(r->stats().shadow_passes_per_resolution.at(256) == expected_cubes.at(256) + (end - first));
    require_validation_clean(*r);
    // Larger than the full-resolution level's: refused.
    VulkanRendererOptions bad = test_options();
    bad.coarse_shadow_resolution = 512;
    CHECK_THROWS_WITH(cornell(bad), Catch::Contains("coarse shadow resolution 512 exceeds the shadow resolution 256"));
}

TEST_CASE("vulkan: layered target images stay bounded when small targets of many layers follow large ones") {
    // A submission's passes are layers of one rendering; its images reach the region's far
    // corner. Without a light (no cubes to bound a group), a pixel list at the far corner of a
    // 1024x1024 target would take 16 layers of the whole target: the group is cut so that the
    // layered images stay within 128 MiB, and the values do not change.
    TriangleScene scene = make_cornell_box();
    scene.lights.clear();
    for (SceneTriangle& t : scene.triangles) t.emitter = false;
    scene.info.sample_dimensions = 2;
    const Lattice lattice(1024, 1024, 5);  // padded 1025 x 1025, level 0 33 x 33
    const PixelSet corner = PixelSet::list({{1024, 1024}, {1000, 1010}});
    VulkanRendererOptions batched = test_options(), single = test_options();
    single.batch_renderings = false;
    VulkanRenderer a(scene, make_sampler(SamplerKind::sobol, 3, 2), batched);
    VulkanRenderer b(scene, make_sampler(SamplerKind::sobol, 3, 2), single);
    for (const PixelSet& set : {PixelSet::lattice_level(0), corner, PixelSet::lattice_level(0), corner}) {
        CHECK(same_bits(shade(a, lattice, set, 0, 16), shade(b, lattice, set, 0, 16)));
        CHECK(a.stats().target_image_bytes <= (uint64_t{128} << 20) + uint64_t{1025} * 1025 * 4 * 16);
    }
    CHECK(a.stats().max_target_image_bytes <= (uint64_t{128} << 20) + uint64_t{1025} * 1025 * 4 * 16);
    CHECK(a.stats().target_renderings < b.stats().target_renderings);  // still grouped
    require_validation_clean(a);
}

TEST_CASE("vulkan: the shadow atlas holds one group's cubes, and a submission is not cut to it") {
    // record renders a group's cubes, then its passes, so the atlas needs one group's layers:
    // at faces of 256 texels (1.5 MiB a cube) a group of the 2 MiB budget is one pass; with
    // coarse faces of 64 texels (96 KiB) it is a whole submission of 16. Faces of 1024 texels
    // (24 MiB a cube) used to cut a submission to 10 passes (the 256 MiB atlas budget); now
    // the submission keeps 16 passes, one group each, and the bits do not change.
    const uint64_t cube_256 = uint64_t{6} * 256 * 256 * 4;
    VulkanRendererOptions full = test_options(), coarse = test_options(), single = test_options();
    coarse.coarse_shadow_resolution = 64;
    single.batch_renderings = false;
    single.coarse_shadow_resolution = 64;
    CHECK(cornell(full)->stats().shadow_atlas_bytes == cube_256);
    CHECK(cornell(coarse)->stats().shadow_atlas_bytes == 16 * cube_256);
    CHECK(cornell(single)->stats().shadow_atlas_bytes == cube_256);

    VulkanRendererOptions large = test_options(), large_single = test_options();
    large.shadow_resolution = large_single.shadow_resolution = 1024;
    large_single.batch_renderings = false;
    auto a = cornell(large), b = cornell(large_single);
    CHECK(a->stats().shadow_atlas_bytes == uint64_t{6} * 1024 * 1024 * 4);
    const Lattice lattice(16, 16, 2);
    const ShadeResult grouped = shade(*a, lattice, PixelSet::lattice_level(1), 0, 16);
    CHECK(a->stats().submissions == 1);
    CHECK(a->stats().shadow_renderings == 16);
    CHECK(same_bits(grouped, shade(*b, lattice, PixelSet::lattice_level(1), 0, 16)));
    require_validation_clean(*a);
}

TEST_CASE("vulkan: results are bit-identical run to run") {
    const Lattice lattice(33, 33, 3);
    std::vector<ShadeResult> runs[2];
    for (auto& results : runs) {
        auto r = cornell();
        results.push_back(shade(*r, lattice, PixelSet::lattice_level(2), 0, 9));
        results.push_back(shade(*r, lattice, PixelSet::lattice_level(3), 5, 8));
        results.push_back(shade(*r, lattice, PixelSet::list({{1, 2}, {30, 31}, {16, 16}}), 0, 40));
        results.push_back(shade(*r, lattice, PixelSet::lattice_level(3), 0, 3, SampleStream::per_pixel));
        require_validation_clean(*r);
    }
    for (size_t k = 0; k < runs[0].size(); ++k) {
        INFO("request " << k);
        CHECK(same_bits(runs[0][k], runs[1][k]));
    }
    // The ring changes nothing: one sample per submission and a ring of one give the same bits.
    VulkanRendererOptions serial = test_options();
    serial.ring_size = 1;
    serial.max_samples_per_submission = 1;
    auto r = cornell(serial);
    CHECK(same_bits(shade(*r, lattice, PixelSet::lattice_level(2), 0, 9), runs[0][0]));
    CHECK(r->stats().submissions == 9);
    require_validation_clean(*r);
}

TEST_CASE("vulkan: per-pixel streams use exactly the host sampler's t_i of each pixel") {
    VulkanRendererOptions o = test_options();
    o.debug_flags = HAB_FLAG_DEBUG_T;
    for (const SamplerKind kind : {SamplerKind::sobol, SamplerKind::halton, SamplerKind::random}) {
        auto r = cornell(o, 11, kind);
        const auto sampler = make_sampler(kind, 11, 4);
        const Lattice lattice(20, 12, 2);  // padded 21 x 13
        const ShadeResult level = shade(*r, lattice, PixelSet::lattice_level(1), 4, 9, SampleStream::per_pixel);
        const ShadeResult list = shade(*r, lattice, PixelSet::list({{20, 12}, {0, 0}, {7, 3}}), 0, 3, SampleStream::per_pixel);
        for (const ShadeResult* res : {&level, &list}) {
            for (size_t k = 0; k < res->pixels.size(); ++k) {
                const Pixel p = res->pixels[k];
                const uint64_t stream = pixel_stream(p.x, p.y);
                for (uint32_t i = res->first_sample; i < res->first_sample + res->sample_count; ++i) {
                    const Rgb v = res->radiance[res->index(k, i)];
                    INFO(to_string(kind) << " pixel (" << p.x << ", " << p.y << ") sample " << i);
                    CHECK(v[0] == sampler->sample(i, 0, stream));
                    CHECK(v[1] == sampler->sample(i, 1, stream));
                    CHECK(v[2] == sampler->sample(i, 2, stream));
                    CHECK(res->depth[res->index(k, i)] == sampler->sample(i, 3, stream));
                }
            }
        }
        require_validation_clean(*r);
    }
}

TEST_CASE("vulkan: the raster pass with shadow maps agrees with the ray-cast pass") {
    // Same shared t_i through both passes: primary visibility agrees except at samples on an
    // edge; shadow-map visibility differs from the exact shadow ray only near shadow
    // boundaries (texel size and bias). Measured at 64x64 with 256^2 faces over 16 samples:
    // depth differs at 0.005% of the entries, radiance beyond 1e-3 relative at 0.085%.
    VulkanRendererOptions o = test_options();
    auto raster = cornell(o);
    o.raycast_shared_stream = true;
    auto ray = cornell(o);
    const Lattice lattice(64, 64, 0);
    const ShadeResult a = shade(*raster, lattice, PixelSet::lattice_level(0), 0, 16);
    const ShadeResult b = shade(*ray, lattice, PixelSet::lattice_level(0), 0, 16);
    CHECK(raster->stats().shadow_passes == 16);
    CHECK(ray->stats().shadow_passes == 0);
    size_t depth_differs = 0, radiance_differs = 0;
    double sum_a = 0, sum_b = 0;
    for (size_t e = 0; e < a.radiance.size(); ++e) {
        if (std::abs(a.depth[e] - b.depth[e]) > 1e-4f * (1.0f + std::abs(b.depth[e]))) ++depth_differs;
        bool close = true;
        for (int c = 0; c < kChannels; ++c) {
            close = close && std::abs(a.radiance[e][c] - b.radiance[e][c]) <= 1e-3f * (1.0f + b.radiance[e][c]);
            sum_a += a.radiance[e][c];
            sum_b += b.radiance[e][c];
        }
        if (!close) ++radiance_differs;
    }
    const double n = static_cast<double>(a.radiance.size());
    const double depth_share = static_cast<double>(depth_differs) / n;
    const double radiance_share = static_cast<double>(radiance_differs) / n;
    INFO("depth differs " << depth_share << ", radiance differs " << radiance_share << ", mean " << sum_a / n / 3
                          << " vs " << sum_b / n / 3);
    CHECK(depth_share < 5e-4);     // measured 4.6e-5 (lavapipe)
    CHECK(radiance_share < 5e-3);  // measured 8.5e-4
    CHECK(std::abs(sum_a - sum_b) / sum_b < 0.005);
    require_validation_clean(*raster);
    require_validation_clean(*ray);
}

TEST_CASE("vulkan: shadow cubes of a light that is not facing down agree with the ray-cast pass") {
    // The shadow pass renders only the cube faces in front of the one-sided light and clips the
    // geometry behind its plane: a light turned about z (tilted 40 degrees; turned 90 degrees
    // onto the left wall, facing +x) exercises other faces than the ceiling light's. A face
    // wrongly left out would read "no occluder" and light the boxes' shadows.
    struct Turn {
        const char* name;
        double degrees;
        Vec3f center;
    };
    for (const Turn& turn : {Turn{"tilted 40 degrees", 40.0, {0.0, 0.6, 0.0}}, Turn{"on the left wall", 90.0, {-0.9, 0.4, 0.0}}}) {
        INFO(turn.name);
        TriangleScene scene = make_cornell_box();
        QuadLight& light = scene.lights.at(0);
        Vec3f old_center{};
        for (int k = 0; k < 3; ++k) old_center[k] = light.corner[k] + 0.5 * (light.edge_u[k] + light.edge_v[k]);
        const double c = std::cos(turn.degrees * std::numbers::pi / 180.0);
        const double s = std::sin(turn.degrees * std::numbers::pi / 180.0);
        const auto rotate = [&](const Vec3f& v) { return Vec3f{c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]}; };
        const auto place = [&](const Vec3f& p) {
            Vec3f q = p;
            for (int k = 0; k < 3; ++k) q[k] -= old_center[k];
            q = rotate(q);
            for (int k = 0; k < 3; ++k) q[k] += turn.center[k];
            return q;
        };
        light.corner = place(light.corner);
        light.edge_u = rotate(light.edge_u);
        light.edge_v = rotate(light.edge_v);
        light.normal = rotate(light.normal);
        for (SceneTriangle& tri : scene.triangles) {
            if (!tri.emitter) continue;
            for (Vec3f& p : tri.p) p = place(p);
            tri.normal = rotate(tri.normal);
        }
        VulkanRendererOptions o = test_options();
        const std::shared_ptr<const Sampler> sampler = make_sampler(SamplerKind::sobol, 7, scene.info.sample_dimensions);
        VulkanRenderer raster(scene, sampler, o);
        o.raycast_shared_stream = true;
        VulkanRenderer ray(scene, sampler, o);
        const Lattice lattice(64, 64, 0);
        const ShadeResult a = shade(raster, lattice, PixelSet::lattice_level(0), 0, 16);
        const ShadeResult b = shade(ray, lattice, PixelSet::lattice_level(0), 0, 16);
        size_t radiance_differs = 0, dark = 0;
        double sum_a = 0, sum_b = 0;
        for (size_t e = 0; e < a.radiance.size(); ++e) {
            bool close = true;
            for (int ch = 0; ch < kChannels; ++ch) {
                close = close && std::abs(a.radiance[e][ch] - b.radiance[e][ch]) <= 1e-3f * (1.0f + b.radiance[e][ch]);
                sum_a += a.radiance[e][ch];
                sum_b += b.radiance[e][ch];
            }
            if (!close) ++radiance_differs;
            if (b.radiance[e][0] == 0.0f) ++dark;  // in shadow or behind the light's plane
        }
        const double n = static_cast<double>(a.radiance.size());
        const double differs_share = static_cast<double>(radiance_differs) / n;
        const double dark_share = static_cast<double>(dark) / n;
        INFO("radiance differs " << differs_share << ", dark " << dark_share << ", mean " << sum_a / n / 3 << " vs "
                                 << sum_b / n / 3);
        CHECK(dark_share > 0.02);  // shadows and unlit walls that the cubes must reproduce
        CHECK(differs_share < 5e-3);  // measured 4.9e-4 (tilted), 1.0e-3 (on the wall)
        CHECK(std::abs(sum_a - sum_b) / sum_b < 0.005);
        require_validation_clean(raster);
        require_validation_clean(ray);
    }
}

TEST_CASE("vulkan: NaN radiance from a shader is replaced by 0, counted, and never returned") {
    VulkanRendererOptions o = test_options();
    o.debug_flags = HAB_FLAG_DEBUG_NAN;  // NaN at target pixels with odd a + b
    auto r = cornell(o);
    auto clean = cornell();
    const Lattice lattice(9, 7, 0);
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        const uint64_t before = r->stats().nonfinite_samples;
        const ShadeResult got = shade(*r, lattice, PixelSet::lattice_level(0), 0, 3, stream);
        const ShadeResult want = shade(*clean, lattice, PixelSet::lattice_level(0), 0, 3, stream);
        size_t odd = 0;
        for (size_t k = 0; k < got.pixels.size(); ++k) {
            const bool odd_pixel = ((got.pixels[k].x + got.pixels[k].y) & 1) == 1;
            for (uint32_t i = 0; i < 3; ++i) {
                const bool poisoned = odd_pixel && want.depth[want.index(k, i)] > 0.0f;  // a surface was shaded
                odd += poisoned ? 1 : 0;
                const Rgb v = got.radiance[got.index(k, i)];
                CHECK(all_finite(v));
                if (poisoned) CHECK(v == Rgb{});
                else CHECK(v == want.radiance[want.index(k, i)]);
            }
        }
        CHECK(odd > 10);
        CHECK(r->stats().nonfinite_samples - before == odd);
    }
    CHECK(clean->stats().nonfinite_samples == 0);
    require_validation_clean(*r);
    require_validation_clean(*clean);
}

TEST_CASE("vulkan: the penumbra under the Cornell box blocks converges as samples grow") {
    // The accumulation buffer (shared stream) with N passes against a 512-pass estimate from
    // another seed, over the floor pixels that the reference sees partly shadowed.
    const Lattice lattice(48, 48, 0);
    auto ref_renderer = cornell(test_options(), 99);
    const ShadeResult ref = shade(*ref_renderer, lattice, PixelSet::lattice_level(0), 0, 512);
    const size_t pixels = ref.pixels.size();
    std::vector<double> reference(pixels, 0.0);
    std::vector<size_t> penumbra;
    for (size_t k = 0; k < pixels; ++k) {
        int lit = 0, dark = 0;
        for (uint32_t i = 0; i < 512; ++i) {
            const Rgb v = ref.radiance[ref.index(k, i)];
            reference[k] += (v[0] + v[1] + v[2]) / 512.0;
            (v[0] + v[1] + v[2] > 0 ? lit : dark) += 1;
        }
        // Floor: the lower third of the image; partly shadowed: 5%..95% of the samples lit.
        if (ref.pixels[k].y >= 32 && lit > 25 && dark > 25) penumbra.push_back(k);
    }
    REQUIRE(penumbra.size() >= 40);
    auto r = cornell();
    const ShadeResult run = shade(*r, lattice, PixelSet::lattice_level(0), 0, 128);
    double previous = 1e30;
    for (const uint32_t n : {2u, 8u, 32u, 128u}) {
        double err = 0;
        for (const size_t k : penumbra) {
            double mean = 0;
            for (uint32_t i = 0; i < n; ++i) {
                const Rgb v = run.radiance[run.index(k, i)];
                mean += (v[0] + v[1] + v[2]) / static_cast<double>(n);
            }
            err += (mean - reference[k]) * (mean - reference[k]);
        }
        const double rmse = std::sqrt(err / static_cast<double>(penumbra.size()));
        INFO(n << " passes: penumbra RMSE " << rmse << " (previous " << previous << ")");
        CHECK(rmse < previous * 0.75);
        previous = rmse;
    }
    require_validation_clean(*r);
    require_validation_clean(*ref_renderer);
}

TEST_CASE("vulkan: a scene without an area light renders no shadow pass and takes 2 dimensions") {
    TriangleScene scene = make_cornell_box();
    scene.lights.clear();
    for (SceneTriangle& t : scene.triangles) t.emitter = false;
    scene.info.sample_dimensions = 2;
    VulkanRenderer r(scene, make_sampler(SamplerKind::sobol, 1, 2), test_options());
    const Lattice lattice(16, 16, 0);
    const ShadeResult out = shade(r, lattice, PixelSet::lattice_level(0), 0, 4);
    CHECK(r.stats().shadow_passes == 0);
    CHECK(r.stats().passes == 4);
    for (const Rgb& v : out.radiance) CHECK(v == Rgb{});  // nothing emits, nothing is lit
    size_t hits = 0;
    for (const float d : out.depth) hits += d > 0 ? 1 : 0;
    CHECK(hits > out.depth.size() / 2);  // yet the surfaces are there
    // The dimensions are the scene's: a 4-dimensional sampler is refused.
    CHECK_THROWS_WITH(VulkanRenderer(scene, make_sampler(SamplerKind::sobol, 1, 4), test_options()),
                      Catch::Contains("2 sample dimensions"));
    require_validation_clean(r);
}

TEST_CASE("vulkan: bad requests are exceptions") {
    auto r = cornell();
    const Lattice lattice(8, 8, 1);
    ShadeResult out;
    CHECK_THROWS_AS(r->shade(lattice, ShadeRequest{3, 3, PixelSet::lattice_level(0), SampleStream::shared}, out),
                    std::invalid_argument);
    CHECK_THROWS_AS(r->shade(lattice, ShadeRequest{0, 1, PixelSet::list({{9, 0}}), SampleStream::shared}, out),
                    std::invalid_argument);
    CHECK_THROWS_AS(r->shade(lattice, ShadeRequest{0, 1, PixelSet::lattice_level(2), SampleStream::shared}, out),
                    std::invalid_argument);
    r->shade(lattice, ShadeRequest{0, 2, PixelSet::list({}), SampleStream::shared}, out);
    CHECK(out.pixels.empty());
    CHECK(out.radiance.empty());
    require_validation_clean(*r);
}

namespace {

// A sampler with fixed light coordinates (t_i[2], t_i[3]) = (u, v) and Sobol' pixel coordinates.
class FixedLightSampler : public Sampler {
public:
    FixedLightSampler(float u, float v)
        : Sampler(SamplerKind::sobol, 3, 4), pixel_(make_sampler(SamplerKind::sobol, 3, 4)), u_(u), v_(v) {}

protected:
    float compute(uint64_t index, int dimension, uint64_t stream) const override {
        if (dimension == 2) return u_;
        if (dimension == 3) return v_;
        return pixel_->sample(index, dimension, stream);
    }

private:
    std::unique_ptr<Sampler> pixel_;
    float u_, v_;
};

// Pixel centres (t_i[0], t_i[1]) = (1/2, 1/2) and the light coordinates of a real sampler:
// the only noise left is the light sample's.
class CentredPixelSampler : public Sampler {
public:
    CentredPixelSampler(SamplerKind kind, uint64_t seed) : Sampler(kind, seed, 4), inner_(make_sampler(kind, seed, 4)) {}

protected:
    float compute(uint64_t index, int dimension, uint64_t stream) const override {
        return dimension < 2 ? 0.5f : inner_->sample(index, dimension, stream);
    }

private:
    std::unique_ptr<Sampler> inner_;
};

TriangleScene split_cornell(int ku, int kv) {
    TriangleScene scene = make_cornell_box();
    scene.lights[0].splitting_u = ku;
    scene.lights[0].splitting_v = kv;
    return scene;
}

}  // namespace

TEST_CASE("vulkan: splitting averages k stratified light samples per primary sample") {
    // k = 2 x 2 at offset (u, v) is the mean of four single-sample renders at the strata
    // ((j_u + u) / 2, (j_v + v) / 2), in both the raster and the ray-cast pass.
    const float u = 0.3f, v = 0.65f;
    const Lattice lattice(24, 24, 0);
    for (const SampleStream stream : {SampleStream::shared, SampleStream::per_pixel}) {
        VulkanRenderer split(split_cornell(2, 2), std::make_shared<FixedLightSampler>(u, v), test_options());
        const ShadeResult got = shade(split, lattice, PixelSet::lattice_level(0), 0, 2, stream);
        std::vector<Rgb> want(got.radiance.size(), Rgb{});
        for (int j = 0; j < 4; ++j) {
            VulkanRenderer one(make_cornell_box(),
                               std::make_shared<FixedLightSampler>((static_cast<float>(j % 2) + u) / 2.0f,
                                                                   (static_cast<float>(j / 2) + v) / 2.0f),
                               test_options());
            const ShadeResult r = shade(one, lattice, PixelSet::lattice_level(0), 0, 2, stream);
            for (size_t e = 0; e < want.size(); ++e) {
                for (int c = 0; c < kChannels; ++c) want[e][c] += r.radiance[e][c] / 4.0f;
            }
            require_validation_clean(one);
        }
        size_t off = 0;
        for (size_t e = 0; e < want.size(); ++e) {
            for (int c = 0; c < kChannels; ++c) {
                if (std::abs(got.radiance[e][c] - want[e][c]) > 1e-4f * (1.0f + want[e][c])) ++off;
            }
        }
        INFO((stream == SampleStream::shared ? "raster" : "ray-cast") << ": " << off << " of " << want.size() * 3
                                                                      << " values off");
        // Raster: a stratum point computed in the shader may land on the neighbouring shadow texel.
        CHECK(off * 1000 <= want.size() * 3);
        if (stream == SampleStream::shared) CHECK(split.stats().shadow_passes == 2 * 4);
        require_validation_clean(split);
    }
}

TEST_CASE("vulkan: splitting lowers the penumbra error at equal primary samples") {
    // Pixel centres only, so that all the noise is the light's: k = 2 x 2 stratified light
    // samples per primary sample against one, both against a 1024-sample estimate.
    const Lattice lattice(32, 32, 0);
    VulkanRenderer ref_renderer(make_cornell_box(), std::make_shared<CentredPixelSampler>(SamplerKind::sobol, 99),
                                test_options());
    const uint32_t ref_n = 1024;
    const ShadeResult ref = shade(ref_renderer, lattice, PixelSet::lattice_level(0), 0, ref_n);
    std::vector<size_t> penumbra;
    std::vector<double> reference(ref.pixels.size(), 0.0);
    for (size_t k = 0; k < ref.pixels.size(); ++k) {
        uint32_t lit = 0;
        for (uint32_t i = 0; i < ref_n; ++i) {
            const Rgb x = ref.radiance[ref.index(k, i)];
            reference[k] += (x[0] + x[1] + x[2]) / ref_n;
            lit += x[0] + x[1] + x[2] > 0 ? 1 : 0;
        }
        if (lit > ref_n / 20 && lit < ref_n - ref_n / 20) penumbra.push_back(k);
    }
    REQUIRE(penumbra.size() >= 20);
    const auto error = [&](VulkanRenderer& r, uint32_t n) {
        const ShadeResult run = shade(r, lattice, PixelSet::lattice_level(0), 0, n);
        double err = 0;
        for (const size_t k : penumbra) {
            double mean = 0;
            for (uint32_t i = 0; i < n; ++i) {
                const Rgb x = run.radiance[run.index(k, i)];
                mean += (x[0] + x[1] + x[2]) / static_cast<double>(n);
            }
            err += (mean - reference[k]) * (mean - reference[k]);
        }
        return std::sqrt(err / static_cast<double>(penumbra.size()));
    };
    for (const SamplerKind kind : {SamplerKind::random, SamplerKind::sobol}) {
        VulkanRenderer plain(make_cornell_box(), std::make_shared<CentredPixelSampler>(kind, 4), test_options());
        VulkanRenderer split(split_cornell(2, 2), std::make_shared<CentredPixelSampler>(kind, 4), test_options());
        for (const uint32_t n : {2u, 8u}) {
            const double e1 = error(plain, n), e4 = error(split, n);
            INFO(to_string(kind) << ", " << n << " primary samples: penumbra RMSE " << e1 << " without, " << e4
                                 << " with 2x2 splitting");
            CHECK(e4 < 0.6 * e1);  // measured 0.35 to 0.42
        }
        require_validation_clean(plain);
        require_validation_clean(split);
    }
    require_validation_clean(ref_renderer);
    TriangleScene bad = split_cornell(5, 4);
    CHECK_THROWS_WITH(VulkanRenderer(bad, make_sampler(SamplerKind::sobol, 1, 4), test_options()),
                      Catch::Contains("splitting 5x4"));
}

// ALGORITHM.md §9-§10 on the Vulkan renderer (lavapipe, validation on): primary passes (depth,
// normal, object, albedo, emission), the reflected light D beside Ls, criterion 4 on a rendered
// box and on a slanted plane, and the effects (textures, depth of field, motion, several lights)
// in both passes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "hw_model/geometry.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/scene_file.hpp"
#include "raster/vulkan_renderer.hpp"
#include "tests/vulkan_support.hpp"

namespace {

using namespace hab;
using hab::test::require_validation_clean;
using hab::test::shade;
using hab::test::test_options;

std::unique_ptr<VulkanRenderer> make(const TriangleScene& scene, uint64_t seed = 3) {
    return std::make_unique<VulkanRenderer>(scene, make_sampler(SamplerKind::sobol, seed, scene.info.sample_dimensions),
                                            test_options());
}

PrimaryResult primary(Renderer& r, const Lattice& lattice, PixelSet set, uint32_t first, uint32_t end) {
    PrimaryResult out;
    r.primary(lattice, ShadeRequest{first, end, std::move(set), SampleStream::shared, false}, out);
    return out;
}

TriangleScene scene_file(const std::string& name) { return load_scene_file(std::string(HAB_SOURCE_DIR) + "/scenes/" + name); }

// One large slanted quad filling the view (no light): a plane whose 1/z is affine on the film.
TriangleScene slanted_plane() {
    TriangleScene scene = make_cornell_box();
    scene.lights.clear();
    scene.triangles.clear();
    const Vec3f a{-3, -3, -1.0}, b{3, -3, 0.5}, c{3, 3, 0.5}, d{-3, 3, -1.0};  // tilted about the y axis
    const Vec3f n{-0.2425356250363330, 0.0, 0.9701425001453319};  // unit, towards the camera
    for (const std::array<Vec3f, 3>& p : {std::array<Vec3f, 3>{a, b, c}, std::array<Vec3f, 3>{a, c, d}}) {
        SceneTriangle t{p, n, {0.5, 0.5, 0.5}, false};
        t.id = 0;
        scene.triangles.push_back(t);
    }
    scene.info.sample_dimensions = 2;
    return scene;
}

}  // namespace

TEST_CASE("vulkan primary: depth, normal, object and albedo of the Cornell box, emitters emit, nothing is nothing") {
    const TriangleScene scene = make_cornell_box();
    auto r = make(scene);
    const Lattice lattice(48, 48, 0);
    const PrimaryResult p = primary(*r, lattice, PixelSet::lattice_level(0), 0, 2);
    const ShadeResult s = shade(*r, lattice, PixelSet::lattice_level(0), 0, 2);
    REQUIRE(p.hits.size() == s.radiance.size());
    size_t emitters = 0, objects_seen = 0, misses = 0;
    std::vector<bool> seen(16, false);
    for (size_t e = 0; e < p.hits.size(); ++e) {
        const PrimarySample& h = p.hits[e];
        if (!h.hit()) {  // past the open front's edges: nothing
            ++misses;
            continue;
        }
        CHECK(h.depth == s.depth[e]);  // the same view depth as the shading pass
        CHECK(std::abs(std::hypot(h.normal[0], h.normal[1], h.normal[2]) - 1.0f) < 1e-5f);
        REQUIRE(h.object >= 0);
        REQUIRE(h.object < 16);
        if (!seen[static_cast<size_t>(h.object)]) ++objects_seen;
        seen[static_cast<size_t>(h.object)] = true;
        if (h.emission[0] > 0.0f) {
            ++emitters;
            CHECK(h.albedo == Rgb{});
            CHECK(h.emission[0] == 18.387f);
            CHECK(h.object == 7);  // after the 7 objects of the box: floor, ceiling, back, 2 walls, 2 boxes
            CHECK(s.radiance[e] == h.emission);  // seen directly, an emitter is its L_e
        } else {
            CHECK(h.albedo[0] > 0.1f);
        }
    }
    CHECK(emitters > 0);
    CHECK(objects_seen == 8);
    CHECK(misses < p.hits.size() / 10);  // the corners past the open front
    CHECK(r->stats().primary_passes == 2);
    CHECK(r->stats().shadow_passes == 2);  // only the shading passes rendered shadow cubes

    // Nothing in view: a scene of one small quad.
    TriangleScene sparse = slanted_plane();
    for (SceneTriangle& t : sparse.triangles) {
        for (Vec3f& v : t.p) {
            v[0] *= 0.1;
            v[1] *= 0.1;
        }
    }
    auto r2 = make(sparse);
    const PrimaryResult q = primary(*r2, lattice, PixelSet::lattice_level(0), 0, 1);
    size_t sparse_misses = 0;
    for (const PrimarySample& h : q.hits) {
        if (!h.hit()) {
            ++sparse_misses;
            CHECK(std::isinf(h.depth));
        }
    }
    CHECK(sparse_misses > q.hits.size() / 2);
    require_validation_clean(*r);
    require_validation_clean(*r2);
}

TEST_CASE("vulkan primary: a pixel-list pass and a lattice level give the full pass's bits") {
    const TriangleScene scene = make_cornell_box();
    auto r = make(scene);
    const Lattice lattice(33, 33, 2);
    const PrimaryResult full = primary(*r, lattice, PixelSet::lattice_level(2), 0, 3);
    const PrimaryResult list = primary(*r, lattice, PixelSet::list({{3, 4}, {30, 1}, {17, 17}, {3, 5}}), 0, 3);
    for (size_t k = 0; k < list.pixels.size(); ++k) {
        for (uint32_t i = 0; i < 3; ++i) {
            const PrimarySample& a = list.hits[list.index(k, i)];
            const PrimarySample& b = full.hits[full.index(lattice.padded_index(list.pixels[k]), i)];
            CHECK(std::memcmp(&a, &b, sizeof(PrimarySample)) == 0);
        }
    }
    require_validation_clean(*r);
}

TEST_CASE("vulkan: pixel lists read back in tiles give the bits of the whole bounding box") {
    // Tiles of 8 (the default), of 1 (a copy per listed pixel) and of 0 (the whole box) over
    // lists whose box is not a multiple of the tile, a repeated pixel, shading with and without
    // D and primary passes, a textured scene and several lights.
    for (const std::string& name : {std::string("cornell"), std::string("texture-checker.json"),
                                    std::string("two-lights.json")}) {
        INFO(name);
        const TriangleScene scene = name == "cornell" ? make_cornell_box() : scene_file(name);
        const Lattice lattice(45, 37, 2);
        const std::vector<Pixel> list = {{3, 4}, {44, 36}, {17, 17}, {3, 5}, {30, 2}, {17, 17}, {9, 30}};
        std::vector<ShadeResult> plain, split;
        std::vector<PrimaryResult> hits;
        for (const uint32_t tile : {0u, 8u, 1u}) {
            VulkanRendererOptions o = test_options();
            o.readback_tile = tile;
            VulkanRenderer r(scene, make_sampler(SamplerKind::sobol, 3, scene.info.sample_dimensions), o);
            plain.push_back(shade(r, lattice, PixelSet::list(list), 2, 7));
            ShadeResult d;
            r.shade(lattice, ShadeRequest{2, 7, PixelSet::list(list), SampleStream::shared, true}, d);
            split.push_back(d);
            hits.push_back(primary(r, lattice, PixelSet::list(list), 0, 4));
            require_validation_clean(r);
        }
        for (size_t t = 1; t < plain.size(); ++t) {
            INFO("tiles " << t);
            CHECK(hab::test::same_bits(plain[t], plain[0]));
            CHECK(hab::test::same_bits(split[t], split[0]));
            REQUIRE(split[t].reflected.size() == split[0].reflected.size());
            CHECK(std::memcmp(split[t].reflected.data(), split[0].reflected.data(),
                              split[0].reflected.size() * sizeof(Rgb)) == 0);
            REQUIRE(hits[t].hits.size() == hits[0].hits.size());
            CHECK(std::memcmp(hits[t].hits.data(), hits[0].hits.data(), hits[0].hits.size() * sizeof(PrimarySample)) == 0);
        }
    }
}

TEST_CASE("vulkan: D beside Ls splits the shading, Ls = Le + albedo D per sample, with or without textures") {
    for (const std::string& name : {std::string("cornell"), std::string("texture-checker.json")}) {
        INFO(name);
        const TriangleScene scene = name == "cornell" ? make_cornell_box() : scene_file(name);
        REQUIRE(scene.info.splits_shading);
        REQUIRE(scene.info.primary_passes);
        auto r = make(scene);
        const Lattice lattice(40, 40, 1);
        ShadeResult plain, split;
        r->shade(lattice, ShadeRequest{0, 3, PixelSet::lattice_level(1), SampleStream::shared, false}, plain);
        r->shade(lattice, ShadeRequest{0, 3, PixelSet::lattice_level(1), SampleStream::shared, true}, split);
        // Ls is the same bits with D asked for; Le + albedo D agrees with it to rounding.
        REQUIRE(std::memcmp(plain.radiance.data(), split.radiance.data(), plain.radiance.size() * sizeof(Rgb)) == 0);
        const PrimaryResult p = primary(*r, lattice, PixelSet::lattice_level(1), 0, 3);
        size_t lit = 0;
        for (size_t e = 0; e < split.radiance.size(); ++e) {
            for (int c = 0; c < kChannels; ++c) {
                const float expected = p.hits[e].emission[c] + p.hits[e].albedo[c] * split.reflected[e][c];
                REQUIRE(split.radiance[e][c] == Approx(expected).epsilon(1e-5).margin(1e-6));
            }
            lit += split.reflected[e][1] > 0.0f ? 1 : 0;
        }
        CHECK(lit > split.radiance.size() / 2);
        require_validation_clean(*r);
    }
}

TEST_CASE("vulkan primary: depth of field, motion and several lights keep working in the primary pass") {
    for (const std::string name : {"cornell-dof.json", "cornell-motion.json", "two-lights.json"}) {
        INFO(name);
        const TriangleScene scene = scene_file(name);
        auto r = make(scene);
        const Lattice lattice(24, 24, 0);
        const PrimaryResult p = primary(*r, lattice, PixelSet::lattice_level(0), 0, 4);
        const ShadeResult s = shade(*r, lattice, PixelSet::lattice_level(0), 0, 4);
        for (size_t e = 0; e < p.hits.size(); ++e) {  // the same view rays (a miss: depth 0 in the shading pass)
            CHECK(p.hits[e].depth == (p.hits[e].hit() ? s.depth[e] : std::numeric_limits<float>::infinity()));
            if (!p.hits[e].hit()) CHECK(s.depth[e] == 0.0f);
        }
        if (r->light_count() > 1) {
            // A light's own renderer sees only its own emitters' emission; the geometry is the same.
            VulkanLightRenderer first(*r, 0), second(*r, 1);
            const PrimaryResult a = primary(first, lattice, PixelSet::lattice_level(0), 0, 4);
            const PrimaryResult b = primary(second, lattice, PixelSet::lattice_level(0), 0, 4);
            for (size_t e = 0; e < p.hits.size(); ++e) {
                CHECK(a.hits[e].object == p.hits[e].object);
                CHECK(a.hits[e].emission[1] + b.hits[e].emission[1] == Approx(p.hits[e].emission[1]));
            }
        }
        require_validation_clean(*r);
    }
}

TEST_CASE("vulkan criterion 4: fires on every edge pixel of the rendered box, on no pixel of a slanted plane") {
    HierarchicalParams params;
    params.levels = 3;
    params.spp = 4;
    params.n_fail = 4;
    params.geometry_criterion = true;
    params.primary_spp = 4;
    const Lattice lattice(64, 64, 3);
    SECTION("the Cornell box") {
        auto r = make(make_cornell_box());
        params.radiance_bound = r->scene().radiance_bound;
        const Reconstruction rec = reconstruct_hierarchical<float>(*r, lattice, params);
        size_t edge = 0;
        for (int l = 1; l <= 3; ++l) {
            for (const Pixel& q : lattice.new_points(l)) {
                const size_t i = lattice.padded_index(q);
                if (rec.geometry[i].id != kMixedObject) continue;
                ++edge;
                INFO("pixel (" << q.x << ", " << q.y << ")");
                CHECK((rec.reasons[i] & reason_geometry) != 0);
            }
        }
        CHECK(edge > 100);
        require_validation_clean(*r);
    }
    SECTION("a slanted plane") {
        auto r = make(slanted_plane());
        params.radiance_bound = 1.0;
        const Reconstruction rec = reconstruct_hierarchical<float>(*r, lattice, params);
        size_t fired = 0;
        for (const uint8_t bits : rec.reasons) fired += (bits & reason_geometry) != 0 ? 1 : 0;
        CHECK(fired == 0);
        for (const PixelGeometry& g : rec.geometry) REQUIRE(g.id == 0);  // the plane fills the view
        require_validation_clean(*r);
    }
}

// The ray-cast pass through its BVH against the same pass testing every triangle
// (VulkanRendererOptions::raycast_brute_force): bit-identical radiance and depth on the
// built-in Cornell box and on every scene file of scenes/ (textures, depth of field, motion
// blur, two lights, meshes), per-pixel streams and the shared stream alike, with the
// validation layer silent. (tests/test_bvh.cpp checks the CPU reference on triangle soups.)
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>

#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/scene_file.hpp"
#include "raster/vulkan_renderer.hpp"
#include "shaders/shared_layout.h"
#include "tests/vulkan_support.hpp"

namespace {

using namespace hab;
using hab::test::require_validation_clean;
using hab::test::same_bits;
using hab::test::shade;
using hab::test::test_options;

void check_bvh_equals_brute_force(const TriangleScene& scene, int width, int height) {
    INFO("scene " << scene.info.name << " (" << scene.triangles.size() << " triangles)");
    const std::shared_ptr<const Sampler> sampler = make_sampler(SamplerKind::sobol, 5, scene.info.sample_dimensions);
    VulkanRendererOptions bvh_options = test_options();
    VulkanRendererOptions brute_options = test_options();
    brute_options.raycast_brute_force = true;
    VulkanRenderer bvh(scene, sampler, bvh_options);
    VulkanRenderer brute(scene, sampler, brute_options);
    const Lattice lattice(width, height, 2);
    size_t lit = 0;
    for (const SampleStream stream : {SampleStream::per_pixel, SampleStream::shared}) {
        VulkanRendererOptions shared_bvh = bvh_options, shared_brute = brute_options;
        shared_bvh.raycast_shared_stream = shared_brute.raycast_shared_stream = true;
        std::unique_ptr<VulkanRenderer> a, b;
        if (stream == SampleStream::shared) {
            a = std::make_unique<VulkanRenderer>(scene, sampler, shared_bvh);
            b = std::make_unique<VulkanRenderer>(scene, sampler, shared_brute);
        }
        Renderer& ra = a ? *a : static_cast<Renderer&>(bvh);
        Renderer& rb = b ? *b : static_cast<Renderer&>(brute);
        const ShadeResult x = shade(ra, lattice, PixelSet::lattice_level(2), 0, 3, stream);
        const ShadeResult y = shade(rb, lattice, PixelSet::lattice_level(2), 0, 3, stream);
        REQUIRE(same_bits(x, y));
        for (const Rgb& v : x.radiance) lit += (v[0] + v[1] + v[2]) > 0.0f;
        if (a) require_validation_clean(*a);
        if (b) require_validation_clean(*b);
    }
    CHECK(lit > 0);  // the images show something
    require_validation_clean(bvh);
    require_validation_clean(brute);
}

}  // namespace

TEST_CASE("vulkan BVH: the ray-cast pass equals testing every triangle on the Cornell box") {
    check_bvh_equals_brute_force(make_cornell_box(), 64, 48);
}

// lavapipe (llvmpipe, Mesa 22.3) ends every loop of a shader invocation once 65535 loop
// iterations have run in it, all loops together: the brute-force pass runs one iteration per
// triangle for the view ray and again per shadow ray, so for a scene of more than about 32 000
// triangles the brute-force pass is itself wrong there (its shadow rays stop early, and beyond
// 65 535 triangles its view rays miss the last triangles: the lights). Such a scene is compared
// on its emitters and its first kLoopLimitSafe other triangles. (The BVH pass runs some
// hundred iterations a ray.)
constexpr size_t kLoopLimitSafe = 30000;

TriangleScene within_loop_limit(TriangleScene scene) {
    if (scene.triangles.size() <= kLoopLimitSafe) return scene;
    std::vector<SceneTriangle> kept;
    for (const SceneTriangle& t : scene.triangles) {
        if (t.emitter || kept.size() < kLoopLimitSafe - 8) kept.push_back(t);
    }
    scene.triangles = std::move(kept);
    return scene;
}

TEST_CASE("vulkan BVH: the ray-cast pass equals testing every triangle on every scene file") {
    size_t largest = 0;
    for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(HAB_SOURCE_DIR) / "scenes")) {
        if (entry.path().extension() != ".json") continue;
        const TriangleScene scene = within_loop_limit(load_scene_file(entry.path()));
        largest = std::max(largest, scene.triangles.size());
        check_bvh_equals_brute_force(scene, 40, 32);
    }
    CHECK(largest > kLoopLimitSafe - 100);  // scenes/dense-mesh.json: a dense mesh among them
}

TEST_CASE("vulkan BVH: a scene larger than the device's buffers is refused naming the buffer and the limit") {
    // One triangle more than the device's storage buffer range holds as vertices (240 bytes a
    // triangle): on lavapipe (128 MiB) about 559 000 small triangles.
    VulkanRendererOptions o = test_options();
    const uint64_t range = VulkanContext(o.context).limits().maxStorageBufferRange;
    const uint64_t triangles = range / (3 * sizeof(gpu::Vertex)) + 1;
    if (triangles > 4'000'000) {
        WARN("device storage buffer range " << range << " B: a scene too large for it would need " << triangles
                                            << " triangles; not built here");
        return;
    }
    TriangleScene scene = make_cornell_box();
    const SceneTriangle small = scene.triangles.front();
    scene.triangles.reserve(scene.triangles.size() + triangles);
    for (uint64_t k = 0; k < triangles; ++k) {
        SceneTriangle t = small;
        for (Vec3f& p : t.p) {
            p[1] += 1e-6 * static_cast<double>(k % 1000);
        }
        scene.triangles.push_back(t);
    }
    const std::shared_ptr<const Sampler> sampler = make_sampler(SamplerKind::sobol, 1, scene.info.sample_dimensions);
    CHECK_THROWS_WITH(VulkanRenderer(scene, sampler, o),
                      Catch::Contains("is too large for Vulkan device") && Catch::Contains("vertices take") &&
                          Catch::Contains("bytes of storage buffer range, beyond its limit of " + std::to_string(range)));
}

// Throughput of the ray-cast pass (prints figures; not a test): the per-pixel-stream pass that
// `hab master` and the independent and adaptive baselines use, on the built-in Cornell box and
// on a scene file, through the BVH and testing every triangle, side by side in one run, and the
// pass with its shading cut short (HAB_FLAG_DEBUG_T: it only reads the pixel's samples), which
// is the fixed cost of the pass and its per-pixel samples; each with the Sobol samples computed
// in the shader (the default) and uploaded from the host (VulkanRendererOptions::device_sobol),
// and with one sample per rendering instead of 16 as tiles of one (small images: lavapipe bins
// a rendering into 64x64 tiles, one thread each).
//
//   build/tests/benchmarks/bench_raycast [--size 256] [--passes 16] [--scene FILE.json] [--device N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>
#include <algorithm>

#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/scene_file.hpp"
#include "raster/vulkan_renderer.hpp"
#include "shaders/shared_layout.h"

namespace {

using namespace hab;
using Clock = std::chrono::steady_clock;

// Seconds per pass of the whole image, after one warm-up request of the same shape.
double seconds_per_pass(VulkanRenderer& r, const Lattice& lattice, uint32_t passes) {
    ShadeResult out;
    const PixelSet all = PixelSet::lattice_level(lattice.levels());
    r.shade(lattice, ShadeRequest{0, 1, all, SampleStream::per_pixel}, out);
    const auto start = Clock::now();
    r.shade(lattice, ShadeRequest{1, 1 + passes, all, SampleStream::per_pixel}, out);
    return std::chrono::duration<double>(Clock::now() - start).count() / passes;
}

}  // namespace

int main(int argc, char** argv) {
    int size = 256, device = -1;
    uint32_t passes = 16;
    std::string scene_file;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i];
        const std::string value = argv[i + 1];
        if (key == "--size") size = std::atoi(value.c_str());
        else if (key == "--passes") passes = static_cast<uint32_t>(std::atoi(value.c_str()));
        else if (key == "--scene") scene_file = value;
        else if (key == "--device") device = std::atoi(value.c_str());
        else {
            std::fprintf(stderr, "bench_raycast: unknown option %s\n", key.c_str());
            return 2;
        }
    }
    if (size < 1 || passes < 1) {
        std::fprintf(stderr, "bench_raycast: --size and --passes must be >= 1\n");
        return 2;
    }
    const TriangleScene scene = scene_file.empty() ? make_cornell_box() : load_scene_file(scene_file);
    const std::shared_ptr<const Sampler> sampler = make_sampler(SamplerKind::sobol, 1, scene.info.sample_dimensions);
    const Lattice lattice(size, size, 0);
    const double pixels = static_cast<double>(size) * size;
    std::printf("scene %s, %zu triangles, %dx%d, %u passes of one sample per pixel (per-pixel stream)\n",
                scene.info.name.c_str(), scene.triangles.size(), size, size, passes);
    struct Variant {
        const char* name;
        bool brute_force;
        uint32_t debug_flags;
        bool device_sobol = true;
        uint32_t per_submission = 16;  // samples per submission: the tiles of one rendering
    };
    double bvh_seconds = 0.0;
    for (const Variant v : {Variant{"bvh", false, 0}, Variant{"every triangle", true, 0},
                            Variant{"samples only (HAB_FLAG_DEBUG_T)", false, HAB_FLAG_DEBUG_T},
                            Variant{"bvh, t_i uploaded from the host", false, 0, false},
                            Variant{"samples only, uploaded", false, HAB_FLAG_DEBUG_T, false},
                            Variant{"bvh, one sample per rendering", false, 0, true, 1}}) {
        if (v.brute_force && scene.triangles.size() > 5000) {
            std::printf("  %-34s skipped: %zu triangles a ray would take minutes a pass\n", v.name, scene.triangles.size());
            continue;
        }
        VulkanRendererOptions o;
        if (device >= 0) o.context.device = device;
        o.raycast_brute_force = v.brute_force;
        o.debug_flags = v.debug_flags;
        o.device_sobol = v.device_sobol;
        o.max_samples_per_submission = v.per_submission;
        VulkanRenderer r(scene, sampler, o);
        const double s = seconds_per_pass(r, lattice, passes);
        if (bvh_seconds == 0.0) bvh_seconds = s;
        std::printf("  %-34s %8.2f ms/pass  %7.3f M samples/s  %5.2fx the bvh's time  (%s)\n", v.name, 1e3 * s,
                    pixels / s / 1e6, s / bvh_seconds, r.context().device_info().name.c_str());
    }

    // BVH shapes (BvhBuildOptions: the largest leaf the SAH may keep, and the SAH's cost of a
    // traversal step in triangle tests), the same hits: each renderer made once, the rounds
    // alternating between them so that the machine's drift falls on all alike.
    struct Shape {
        int max_leaf;
        double traversal_cost;
    };
    const std::vector<Shape> shapes = {{4, 1.0}, {8, 1.0}, {16, 1.0}, {16, 2.0}, {32, 2.0}};
    std::vector<std::unique_ptr<VulkanRenderer>> renderers;
    for (const Shape& shape : shapes) {
        VulkanRendererOptions o;
        if (device >= 0) o.context.device = device;
        o.bvh.max_leaf_triangles = shape.max_leaf;
        o.bvh.traversal_cost = shape.traversal_cost;
        renderers.push_back(std::make_unique<VulkanRenderer>(scene, sampler, o));
    }
    constexpr int kRounds = 3;
    std::vector<std::vector<double>> seconds(shapes.size());
    for (int round = 0; round < kRounds; ++round) {
        for (size_t k = 0; k < shapes.size(); ++k) seconds[k].push_back(seconds_per_pass(*renderers[k], lattice, passes));
    }
    std::printf("BVH shapes, %d alternating rounds (median, and the range):\n", kRounds);
    double first_median = 0.0;
    for (size_t k = 0; k < shapes.size(); ++k) {
        std::vector<double>& t = seconds[k];
        std::sort(t.begin(), t.end());
        const double median = t[t.size() / 2];
        if (k == 0) first_median = median;
        std::printf("  leaves of at most %2d, traversal step = %.0f triangle tests  %8.2f ms/pass (%.2f - %.2f)  %5.2fx the "
                    "first's time\n",
                    shapes[k].max_leaf, shapes[k].traversal_cost, 1e3 * median, 1e3 * t.front(), 1e3 * t.back(),
                    median / first_median);
    }
    return 0;
}

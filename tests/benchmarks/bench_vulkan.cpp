// Throughput of the Vulkan renderer (prints figures; not a test): shaded samples per second for
// full-resolution passes and for each lattice level at 512x512, the fixed cost of a pass, and
// the ratio to a trivial full-screen pass of the same size (the device's fill rate for this
// pipeline). Shared-stream raster passes, the built-in Cornell box. Each figure side by side:
// a submission's passes and cubes as layers of one rendering each (batched, the default) and
// one rendering per pass (VulkanRendererOptions::batch_renderings = false).
//
//   build/tests/benchmarks/bench_vulkan [--size 512] [--levels 4] [--passes 32] [--shadow 512]
//                                       [--coarse N (coarse levels' cubes; 0 off)] [--device N]
//                                       [--rounds 3 (measurements per figure, their median)]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/vulkan_renderer.hpp"

namespace {

using namespace hab;
using Clock = std::chrono::steady_clock;

// Seconds per pass: `passes` samples of `set`, after one warm-up request of the same shape.
// `reflected`: D asked for too (demodulated shading: two attachments read back).
double seconds_per_pass(VulkanRenderer& r, const Lattice& lattice, const PixelSet& set, uint32_t passes,
                        bool reflected = false) {
    ShadeResult out;
    r.shade(lattice, ShadeRequest{0, 2, set, SampleStream::shared, reflected}, out);
    const auto start = Clock::now();
    r.shade(lattice, ShadeRequest{2, 2 + passes, set, SampleStream::shared, reflected}, out);
    return std::chrono::duration<double>(Clock::now() - start).count() / passes;
}

// Seconds per pass of each renderer on the same request shape: the median of `rounds`
// measurements, taken in turns (round k starts with renderer k mod n), so that the machine's
// drift and noise fall on every column alike.
std::vector<double> side_by_side(const std::vector<VulkanRenderer*>& renderers, const Lattice& lattice,
                                 const PixelSet& set, uint32_t passes, int rounds, bool reflected = false) {
    const size_t n = renderers.size();
    std::vector<std::vector<double>> times(n);
    for (int round = 0; round < rounds; ++round) {
        for (size_t k = 0; k < n; ++k) {
            const size_t which = (k + static_cast<size_t>(round)) % n;
            times[which].push_back(seconds_per_pass(*renderers[which], lattice, set, passes, reflected));
        }
    }
    std::vector<double> medians;
    for (std::vector<double>& t : times) {
        std::sort(t.begin(), t.end());
        medians.push_back(t[t.size() / 2]);
    }
    return medians;
}

// A quad filling the view at the back wall's depth, no light: the cheapest full-screen pass
// the same raster pipeline can draw (no shadow pass, no lighting).
TriangleScene trivial_scene() {
    TriangleScene scene = make_cornell_box();
    scene.triangles.clear();
    scene.lights.clear();
    scene.info.name = "trivial";
    scene.info.sample_dimensions = 2;
    const double z = -1.0, h = 3.0;
    const Vec3f a{-h, -h, z}, b{h, -h, z}, c{h, h, z}, d{-h, h, z};
    scene.triangles.push_back(SceneTriangle{{a, b, c}, {0, 0, 1}, {0.5, 0.5, 0.5}, false});
    scene.triangles.push_back(SceneTriangle{{a, c, d}, {0, 0, 1}, {0.5, 0.5, 0.5}, false});
    return scene;
}

}  // namespace

int main(int argc, char** argv) {
    int size = 512, levels = 4, device = -1, rounds = 3;
    uint32_t passes = 32, shadow = 512, coarse = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i];
        const long value = std::strtol(argv[i + 1], nullptr, 10);
        if (key == "--size") size = static_cast<int>(value);
        else if (key == "--levels") levels = static_cast<int>(value);
        else if (key == "--passes") passes = static_cast<uint32_t>(value);
        else if (key == "--shadow") shadow = static_cast<uint32_t>(value);
        else if (key == "--coarse") coarse = static_cast<uint32_t>(value);
        else if (key == "--device") device = static_cast<int>(value);
        else if (key == "--rounds") rounds = static_cast<int>(std::max(1L, value));
        else {
            std::fprintf(stderr, "bench_vulkan: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    try {
        VulkanRendererOptions options;
        options.context.device = device;
        options.shadow_resolution = shadow;
        options.coarse_shadow_resolution = coarse;
        VulkanRendererOptions single_options = options;
        single_options.batch_renderings = false;
        const TriangleScene cornell = make_cornell_box();
        VulkanRenderer r(cornell, make_sampler(SamplerKind::sobol, 1, 4), options);
        VulkanRenderer r_single(cornell, make_sampler(SamplerKind::sobol, 1, 4), single_options);
        VulkanRendererOptions box_options = options;  // a pixel list reads back its whole bounding box
        box_options.readback_tile = 0;
        VulkanRenderer r_box(cornell, make_sampler(SamplerKind::sobol, 1, 4), box_options);
        TriangleScene unlit = cornell;
        unlit.lights.clear();
        for (SceneTriangle& t : unlit.triangles) t.emitter = false;
        unlit.info.sample_dimensions = 2;
        VulkanRenderer r_unlit(unlit, make_sampler(SamplerKind::sobol, 1, 2), options);
        VulkanRenderer trivial(trivial_scene(), make_sampler(SamplerKind::sobol, 1, 2), options);
        const Lattice lattice(size, size, levels);
        std::printf("device: %s\n", r.context().device_info().name.c_str());
        std::printf("image %dx%d, levels %d (padded %dx%d), shadow cube faces %u^2 (coarse levels: %s), %u passes per "
                    "figure, up to %u per submission;\neach figure the median of %d rounds (--rounds), taken in turns with "
                    "the other columns of its row\n\n",
                    size, size, levels, lattice.padded_width(), lattice.padded_height(), shadow,
                    coarse == 0 ? "the same" : ("at least " + std::to_string(coarse) + "^2").c_str(), passes,
                    options.max_samples_per_submission, rounds);

        const PixelSet one = PixelSet::list({Pixel{size / 2, size / 2}});
        const std::vector<double> fixed_costs = side_by_side({&r, &r_single, &r_unlit, &trivial}, lattice, one, passes, rounds);
        const double fixed = fixed_costs[0], fixed_single = fixed_costs[1], fixed_unlit = fixed_costs[2],
                     fixed_trivial = fixed_costs[3];
        std::printf("fixed cost per pass (a 1-pixel list): %.3f ms with the shadow cube (%.3f ms one rendering per "
                    "pass), %.3f ms without light, %.3f ms trivial\n",
                    fixed * 1e3, fixed_single * 1e3, fixed_unlit * 1e3, fixed_trivial * 1e3);
        const PixelSet full_set = PixelSet::lattice_level(levels);
        const double t_trivial = side_by_side({&trivial}, lattice, full_set, passes, rounds)[0];
        const double full_pixels = static_cast<double>(lattice.padded_pixels());
        std::printf("trivial full-screen pass %dx%d: %.3f ms, %.1f Mpixel/s (the fill rate)\n\n",
                    lattice.padded_width(), lattice.padded_height(), t_trivial * 1e3, full_pixels / t_trivial / 1e6);

        std::printf("%-6s %-10s %6s %10s %12s %12s %14s %12s %18s %18s\n", "level", "target", "cube", "ms/pass",
                    "1 rendering", "Msamples/s", "ms/pass unlit", "x trivial", "x (share + fixed)", "unlit x (s + f)");
        for (int level = 0; level <= levels; ++level) {
            const PixelSet set = PixelSet::lattice_level(level);
            const std::vector<double> row = side_by_side({&r, &r_single, &r_unlit}, lattice, set, passes, rounds);
            const double t = row[0], t_single = row[1], t_unlit = row[2];
            const double pixels = static_cast<double>(lattice.points(level));
            const double share = t_trivial * pixels / full_pixels;  // this level's share of the fill rate
            std::printf("%-6d %4dx%-5d %6u %10.3f %12.3f %12.2f %14.3f %12.2f %18.2f %18.2f\n", level,
                        lattice.level_width(level), lattice.level_height(level),
                        r.shadow_resolution_of_stride(1 << (levels - level)), t * 1e3, t_single * 1e3, pixels / t / 1e6,
                        t_unlit * 1e3, t / share, t / (share + fixed_trivial), t_unlit / (share + fixed_trivial));
        }
        // Pixel lists (the failsafe samples): a pass costs its region (the list's bounding box)
        // or its listed pixels? Every k-th pixel of the full-resolution target, so that the
        // bounding box is always (nearly) the whole image.
        {
            const double t_full = side_by_side({&r}, lattice, full_set, passes, rounds)[0];
            std::printf("\npixel lists over the whole image (bounding box %dx%d): ms/pass (one rendering per pass; "
                        "the whole box read back | the same three with D, demodulated), against %.3f ms for the whole "
                        "level\n",
                        lattice.padded_width(), lattice.padded_height(), t_full * 1e3);
            const auto row_of = [&](const std::string& what, const std::vector<Pixel>& list) {
                const PixelSet set = PixelSet::list(list);
                const std::vector<double> row = side_by_side({&r, &r_single, &r_box}, lattice, set, passes, rounds);
                const std::vector<double> d = side_by_side({&r, &r_single, &r_box}, lattice, set, passes, rounds, true);
                std::printf("  %-20s (%6zu listed, %5.1f%%): %7.3f ms (%.3f; %.3f) | %7.3f ms (%.3f; %.3f)\n",
                            what.c_str(), list.size(), 100.0 * static_cast<double>(list.size()) / full_pixels,
                            row[0] * 1e3, row[1] * 1e3, row[2] * 1e3, d[0] * 1e3, d[1] * 1e3, d[2] * 1e3);
            };
            for (const int every : {4096, 256, 32, 8, 2}) {
                std::vector<Pixel> list;
                for (int k = 0; k < lattice.padded_pixels(); k += every) {
                    list.push_back(Pixel{k % lattice.padded_width(), k / lattice.padded_width()});
                }
                list.push_back(Pixel{lattice.padded_width() - 1, lattice.padded_height() - 1});
                row_of("every " + std::to_string(every) + "-th pixel", list);
            }
            // The shape of a failsafe list: the box's silhouettes and creases, the pixels whose
            // object (one primary sample) differs from a 4-neighbour's.
            PrimaryResult hits;
            r.primary(lattice, ShadeRequest{0, 1, full_set, SampleStream::shared}, hits);
            const auto object_at = [&](int x, int y) { return hits.hits[lattice.padded_index({x, y})].object; };
            std::vector<Pixel> edges;
            for (int y = 0; y < lattice.padded_height(); ++y) {
                for (int x = 0; x < lattice.padded_width(); ++x) {
                    const int32_t o = object_at(x, y);
                    if ((x > 0 && object_at(x - 1, y) != o) || (y > 0 && object_at(x, y - 1) != o) ||
                        (x + 1 < lattice.padded_width() && object_at(x + 1, y) != o) ||
                        (y + 1 < lattice.padded_height() && object_at(x, y + 1) != o)) {
                        edges.push_back({x, y});
                    }
                }
            }
            row_of("object edges", edges);
        }
        // The effects' per-pass cost: the full-resolution pass of the Cornell box with a thin lens,
        // with the small box moving, with both (the pass's own lens point, projection and pose).
        {
            TriangleScene lens = cornell, moving = cornell, both = cornell;
            lens.camera.aperture_radius = both.camera.aperture_radius = 0.05;
            lens.camera.focus_distance = both.camera.focus_distance = 3.9;
            AnimatedTransform motion;
            motion.name = "small-box";
            motion.close.translate = {0.15, 0.0, 0.1};
            moving.animated = both.animated = {motion};
            for (size_t k = 10; k < 22; ++k) moving.triangles[k].object = both.triangles[k].object = 0;
            const double t_plain = seconds_per_pass(r, lattice, full_set, passes);
            std::printf("\nfull-resolution pass: %.3f ms static pinhole", t_plain * 1e3);
            for (TriangleScene* s : {&lens, &moving, &both}) {
                s->info.sample_dimensions = sample_layout(*s).dimensions;
                VulkanRenderer fx(*s, make_sampler(SamplerKind::sobol, 1, s->info.sample_dimensions), options);
                std::printf(", %.3f ms %s", seconds_per_pass(fx, lattice, full_set, passes) * 1e3,
                            s == &lens ? "thin lens" : s == &moving ? "motion" : "lens + motion");
            }
            std::printf("\n");
        }
        std::printf("\n'cube': texels a side of the level's shadow cube faces; '1 rendering': one rendering per pass\n"
                    "and per pass's cubes instead of a submission's as layers of one each.\n"
                    "'x trivial': a pass over the level against its pixel share of the trivial full-screen pass;\n"
                    "'x (share + fixed)': against that share plus the trivial pass's fixed cost; 'unlit': the\n"
                    "same scene without its light (no shadow pass).\n");
        if (!r.context().validation_messages().empty()) std::printf("validation messages!\n");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_vulkan: %s\n", e.what());
        return 1;
    }
    return 0;
}

// Prints RMSE against a master for each method at 1, 2, 4, 8, 16 and 32 spp on both analytic
// scenes (mean and spread over seeds), and the golden model's own cost per shaded sample next
// to the integrand's. Not a test: figures only.
//
//   build/tests/benchmarks/bench_quality [--master-spp 2500] [--seeds 3] [--sampler sobol]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "hw_model/baselines.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/timed_renderer.hpp"
#include "raster/analytic_scenes.hpp"

using namespace hab;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Run {
    double rmse;
    double spp;
};

Run run_method(const std::string& method, Renderer& renderer, int w, int h, uint32_t spp, const Image& master) {
    if (method == "hierarchical") {
        HierarchicalParams p;
        p.spp = spp;
        p.n_fail = static_cast<int>(spp);
        const auto r = reconstruct_hierarchical<double>(renderer, Lattice(w, h, p.levels), p);
        return {rmse(r.cropped(), master), r.spp()};
    }
    BaselineResult b;
    if (method == "accum") b = render_accumulation_buffer(renderer, w, h, spp);
    if (method == "independent") b = render_independent(renderer, w, h, spp);
    if (method == "adaptive") b = render_adaptive(renderer, w, h, spp, RgbT<double>{{0.4, 0.3, 0.6}});
    return {rmse(b.image, master), b.spp()};
}

}  // namespace

int main(int argc, char** argv) {
    uint32_t master_spp = 2500;
    int seeds = 3;
    SamplerKind kind = SamplerKind::sobol;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--master-spp")) master_spp = static_cast<uint32_t>(std::atoi(argv[i + 1]));
        else if (!std::strcmp(argv[i], "--seeds")) seeds = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--sampler")) kind = parse_sampler_kind(argv[i + 1]);
        else {
            std::fprintf(stderr, "bench_quality: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    const std::vector<std::string> methods{"hierarchical", "accum", "independent", "adaptive"};
    const std::vector<uint32_t> budgets{1, 2, 4, 8, 16, 32};
    std::printf("sampler %s, %d seeds, masters pixel by pixel with %u spp\n", std::string(to_string(kind)).c_str(),
                seeds, master_spp);

    for (const auto& entry : analytic_scenes()) {
        const SceneInfo& info = entry.info;
        const int w = info.default_width, h = info.default_height;
        auto master_renderer = make_analytic_scene(info.name, make_sampler(kind, 1000003, info.sample_dimensions));
        const auto master_start = Clock::now();
        const Image master = render_independent(*master_renderer, w, h, master_spp).image;
        std::printf("\nscene %s %dx%d (master: %.1f s)\n", info.name.c_str(), w, h, seconds_since(master_start));
        std::printf("%-13s %5s %10s %10s %10s\n", "method", "spp", "shaded", "RMSE", "spread");
        for (const std::string& method : methods) {
            for (uint32_t spp : budgets) {
                std::vector<Run> runs;
                for (int s = 0; s < seeds; ++s) {
                    auto renderer = make_analytic_scene(info.name, make_sampler(kind, static_cast<uint64_t>(s + 1), info.sample_dimensions));
                    runs.push_back(run_method(method, *renderer, w, h, spp, master));
                }
                double mean = 0, shaded = 0, lo = 1e30, hi = 0;
                for (const Run& r : runs) {
                    mean += r.rmse / static_cast<double>(runs.size());
                    shaded += r.spp / static_cast<double>(runs.size());
                    lo = std::min(lo, r.rmse);
                    hi = std::max(hi, r.rmse);
                }
                std::printf("%-13s %5u %10.3f %10.5f %10.5f\n", method.c_str(), spp, shaded, mean, hi - lo);
            }
        }
    }

    // Cost of the golden model itself, with the time spent inside the integrand shown apart.
    std::printf("\ngolden model cost (softshadow 512x512, 16 spp, m = 6, fp64):\n");
    const auto& entry = find_analytic_scene("softshadow");
    auto renderer = make_analytic_scene("softshadow", make_sampler(kind, 1, entry.info.sample_dimensions));
    TimedRenderer timed(*renderer);
    HierarchicalParams p;
    p.spp = 16;
    p.levels = 6;
    p.n_fail = 16;
    const auto start = Clock::now();
    const auto r = reconstruct_hierarchical<double>(timed, Lattice(512, 512, 6), p);
    const double total = seconds_since(start);
    const double per_sample = 1e9 / static_cast<double>(r.shaded_samples);
    std::printf("  shaded samples      %llu (%.3f spp)\n", static_cast<unsigned long long>(r.shaded_samples), r.spp());
    std::printf("  integrand           %.1f ns per shaded sample (%.3f s)\n", timed.seconds * per_sample, timed.seconds);
    std::printf("  golden model        %.1f ns per shaded sample (%.3f s)\n", (total - timed.seconds) * per_sample,
                total - timed.seconds);
    return 0;
}

// The controller model's speed: simulated cycles per second and samples per second on one
// frame, and the model's host time against the renderer's on the same frame (the ratio).
// Not a test: figures only.
//
//   build/tests/benchmarks/bench_controller [--scene softshadow|cornell] [--width 512]
//       [--height 512] [--spp 4] [--schedule sample-major|level-major] [--repeat 3]
//       [--fast-forward 1|0]
//
// Times are given twice: wall clock, and CPU time, which a loaded machine disturbs far less:
// the model's is this thread's (CLOCK_THREAD_CPUTIME_ID) outside Renderer::shade, the
// renderer's the whole process's inside it (lavapipe renders on worker threads).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <time.h>

#include "hw_model/controller/controller.hpp"
#include "hw_model/golden_model.hpp"
#include "raster/analytic_scenes.hpp"
#include "raster/cornell_box.hpp"
#include "raster/vulkan_renderer.hpp"

using namespace hab;
using Clock = std::chrono::steady_clock;

namespace {

double cpu_seconds(clockid_t clock) {
    timespec t{};
    clock_gettime(clock, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double thread_cpu_seconds() { return cpu_seconds(CLOCK_THREAD_CPUTIME_ID); }

// Adds up the CPU time spent inside the renderer: this thread's, and the process's.
class CpuTimedRenderer : public Renderer {
public:
    explicit CpuTimedRenderer(Renderer& inner) : inner_(inner) {}
    const SceneInfo& scene() const override { return inner_.scene(); }
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override {
        const double start = thread_cpu_seconds(), process_start = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
        inner_.shade(lattice, request, out);
        thread_seconds += thread_cpu_seconds() - start;
        process_seconds += cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - process_start;
    }
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override {
        const double start = thread_cpu_seconds(), process_start = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
        inner_.primary(lattice, request, out);
        thread_seconds += thread_cpu_seconds() - start;
        process_seconds += cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - process_start;
    }
    double thread_seconds = 0.0;
    double process_seconds = 0.0;

private:
    Renderer& inner_;
};

}  // namespace

int main(int argc, char** argv) {
    std::string scene = "softshadow", schedule = "sample-major";
    int width = 512, height = 512, repeat = 3;
    bool fast_forward = true;
    double spp = 4.0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i];
        const char* value = argv[i + 1];
        if (key == "--scene") scene = value;
        else if (key == "--width") width = std::atoi(value);
        else if (key == "--height") height = std::atoi(value);
        else if (key == "--spp") spp = std::atof(value);
        else if (key == "--schedule") schedule = value;
        else if (key == "--repeat") repeat = std::max(1, std::atoi(value));
        else if (key == "--fast-forward") fast_forward = std::atoi(value) != 0;
        else {
            std::fprintf(stderr, "bench_controller: unknown option %s\n", key.c_str());
            return 2;
        }
    }
    std::unique_ptr<Renderer> renderer;
    if (scene == "cornell") {
        renderer = std::make_unique<VulkanRenderer>(make_cornell_box(),
                                                    make_sampler(SamplerKind::sobol, 1, cornell_box_info().sample_dimensions));
    } else {
        renderer = make_analytic_scene(scene, make_sampler(SamplerKind::sobol, 1, find_analytic_scene(scene).info.sample_dimensions));
    }
    const Lattice lattice(width, height, 4);
    HierarchicalParams params;
    params.spp = spp;
    params.n_fail = std::max(1, static_cast<int>(spp + 0.5));
    params.radiance_bound = renderer->scene().radiance_bound;
    const ctl::SchedulePolicy policy = ctl::parse_schedule_policy(schedule);

    // The renderer alone on the same frame: the golden model's passes (its own cost is small
    // next to the renderer's, and is subtracted by timing the renderer inside the controller).
    std::printf("scene %s, %dx%d, %g spp, levels 4, %s, default hardware configuration, fast-forward %s\n", scene.c_str(),
                width, height, spp, schedule.c_str(), fast_forward ? "on" : "off");
    double best_cps = 0, best_ratio = 1e300, best_sps = 0, best_cpu_ratio = 1e300, best_model_cpu_cps = 0;
    for (int r = 0; r < repeat; ++r) {
        CpuTimedRenderer timed(*renderer);
        ctl::Controller controller(timed, lattice, params, ctl::ControllerConfig{}, policy);
        controller.simulator().set_fast_forward(fast_forward);
        const double cpu_start = thread_cpu_seconds();
        const ctl::ControllerResult result = controller.run();
        // Thread CPU time: on a loaded machine it shows what the wall clock hides.
        const double cpu = thread_cpu_seconds() - cpu_start;
        const double model_cpu = cpu - timed.thread_seconds;
        const double cpu_ratio = model_cpu / timed.process_seconds;
        const double model = result.wall_seconds - result.renderer_seconds;
        const double cps = static_cast<double>(result.cycles) / result.wall_seconds;
        const double model_cps = static_cast<double>(result.cycles) / model;
        const double sps = static_cast<double>(result.reconstruction.shaded_samples) / result.wall_seconds;
        const double ratio = model / result.renderer_seconds;
        std::printf("run %d: %llu cycles (%llu to the final level), %llu samples, wall %.3f s = renderer %.3f s + model %.3f s\n",
                    r, static_cast<unsigned long long>(result.cycles),
                    static_cast<unsigned long long>(result.reconstruction_cycles),
                    static_cast<unsigned long long>(result.reconstruction.shaded_samples), result.wall_seconds,
                    result.renderer_seconds, model);
        std::printf("  simulated cycles/s %.4g (model only %.4g; per CPU second %.4g), samples/s %.4g, model/renderer time %.3g\n",
                    cps, model_cps, static_cast<double>(result.cycles) / cpu, sps, ratio);
        std::printf("  CPU: renderer %.3f s + model %.3f s, model/renderer CPU time %.3g, model cycles per CPU second %.4g, "
                    "%llu cycles jumped with every unit quiet\n",
                    timed.process_seconds, model_cpu, cpu_ratio, static_cast<double>(result.cycles) / model_cpu,
                    static_cast<unsigned long long>(controller.simulator().skipped_cycles()));
        best_cps = std::max(best_cps, cps);
        best_sps = std::max(best_sps, sps);
        best_ratio = std::min(best_ratio, ratio);
        best_cpu_ratio = std::min(best_cpu_ratio, cpu_ratio);
        best_model_cpu_cps = std::max(best_model_cpu_cps, static_cast<double>(result.cycles) / model_cpu);
    }
    std::printf("best: simulated cycles/s %.4g, samples/s %.4g, model/renderer time %.3g (CPU time %.3g), model cycles "
                "per CPU second %.4g (issue 14's target: at least 2e7)\n",
                best_cps, best_sps, best_ratio, best_cpu_ratio, best_model_cpu_cps);
    return 0;
}

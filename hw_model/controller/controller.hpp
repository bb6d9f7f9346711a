#pragma once
// The cycle-level model of the hierarchical accumulation buffer's graphics controller:
// renderer -> PassScheduler / RendererPort -> SampleAccumulator -> PyramidMemory <- Refiner
// <-> FailsafeRequester, and ScanOut, wired on one Simulator (docs/controller.md). With fp32
// words its image, flags and shaded-sample counts equal reconstruct_hierarchical<float>.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "hw_model/controller/config.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pass_scheduler.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/simulator.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/image.hpp"
#include "hw_model/renderer.hpp"

namespace hab::ctl {

struct ControllerResult {
    Reconstruction reconstruction;  // as the golden model returns it (estimate/corrector left 0)
    Image display;                  // the scan-out's final frame (empty when scan-out is off)
    uint64_t cycles = 0;            // simulated cycles until every unit is done
    uint64_t reconstruction_cycles = 0;  // until L̂ of the finest level is written
    double wall_seconds = 0.0;      // host time of the simulation, renderer included
    double renderer_seconds = 0.0;  // host time spent inside Renderer::shade
    nlohmann::json stats;           // the registry, by name
};

class Controller {
public:
    // Validates params (std::invalid_argument) and builds the units and links.
    Controller(Renderer& renderer, const Lattice& lattice, const HierarchicalParams& params, const ControllerConfig& config,
               SchedulePolicy policy = SchedulePolicy::sample_major);
    ~Controller();
    Controller(const Controller&) = delete;
    Controller& operator=(const Controller&) = delete;

    // Every pass boundary: the pass whose samples are all in the pyramid, the cycle, and the
    // pyramid's contents at that moment.
    std::function<void(const PassRequest& pass, uint64_t cycle, const PyramidStore& store)> on_pass_done;
    // Every completed level, and every frame the scan-out completes.
    std::function<void(int level, uint64_t cycle, const PyramidStore& store)> on_level_done;
    std::function<void(const Image& frame, int level, uint64_t cycle)> on_frame;

    // Runs to the end (once).
    ControllerResult run();

    Simulator& simulator();
    const PyramidStore& store() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The algorithm parameters as JSON (the "algorithm" part of the resolved configuration).
nlohmann::json to_json(const HierarchicalParams& params);

}  // namespace hab::ctl

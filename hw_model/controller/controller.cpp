#include "hw_model/controller/controller.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "hw_model/controller/failsafe_requester.hpp"
#include "hw_model/controller/geometry_builder.hpp"
#include "hw_model/controller/memory_energy.hpp"
#include "hw_model/controller/memory_router.hpp"
#include "hw_model/controller/pyramid_memory.hpp"
#include "hw_model/controller/record_cache.hpp"
#include "hw_model/controller/sram_memory.hpp"
#include "hw_model/controller/refiner.hpp"
#include "hw_model/controller/renderer_port.hpp"
#include "hw_model/controller/sample_accumulator.hpp"
#include "hw_model/controller/scan_out.hpp"
#include "hw_model/timed_renderer.hpp"

namespace hab::ctl {

namespace {

using Clock = std::chrono::steady_clock;

HierarchicalParams checked(const HierarchicalParams& params, const Lattice& lattice, const MemoryConfig& memory) {
    validate(params);
    if (!memory.record_min_max && params.levels > 0) {
        throw std::invalid_argument("memory.record_min_max: false drops the min and max words the radiance criteria read; only "
                                    "an accumulation buffer (m = 0) runs without them, this run has m = " +
                                    std::to_string(params.levels));
    }
    if (params.levels != lattice.levels()) {
        throw std::invalid_argument("parameters ask for m = " + std::to_string(params.levels) +
                                    " levels but the lattice has " + std::to_string(lattice.levels()));
    }
    return params;
}

}  // namespace

// The records the level store holds (memory.sram.policy): levels coarse to fine, each whole
// (its level store and Z records) or not at all; "coarsest-first" stops at the first that does
// not fit, "fill" goes on with the finer ones. One too small for level 0 holds nothing (the
// same hardware running a frame whose coarsest level is too large for it, as the accumulation
// buffer's one full-resolution level is): sram.level0_bytes says what level 0 needed.
std::vector<AddressRange> on_chip_ranges(const PyramidStore& store, int levels, const SramConfig& sram, const StatsScope& stats) {
    std::vector<AddressRange> ranges;
    uint64_t left = sram.bytes, levels_on_chip = 0;
    for (int l = 0; l <= levels; ++l) {
        uint64_t bytes = 0;
        const auto level = store.level_ranges(l);
        for (const auto& [begin, end] : level) bytes += end - begin;
        if (l == 0) stats.counter("level0_bytes") = bytes;
        if (level.empty()) continue;
        if (bytes > left) {
            if (sram.policy == "coarsest-first") break;
            continue;
        }
        left -= bytes;
        ++levels_on_chip;
        for (const auto& [begin, end] : level) ranges.push_back({begin, end});
    }
    std::sort(ranges.begin(), ranges.end(), [](const AddressRange& a, const AddressRange& b) { return a.begin < b.begin; });
    // Adjacent ranges as one (level order: consecutive levels' slices of a region touch).
    std::vector<AddressRange> merged;
    for (const AddressRange& r : ranges) {
        if (!merged.empty() && merged.back().end == r.begin) {
            merged.back().end = r.end;
        } else {
            merged.push_back(r);
        }
    }
    ranges = std::move(merged);
    stats.counter("levels_on_chip") = levels_on_chip;
    stats.counter("footprint_bytes") = sram.bytes - left;
    return ranges;
}

struct Controller::Impl {
    Impl(Renderer& renderer, const Lattice& lattice_in, const HierarchicalParams& params_in, const ControllerConfig& config_in,
         SchedulePolicy policy)
        : lattice(lattice_in),
          params(checked(params_in, lattice_in, config_in.memory)),
          config(config_in),
          n(samples_per_level(lattice, params)),
          drawn(samples_drawn_per_level(n)),
          timed(renderer),
          sim(config.watchdog_cycles),
          store(lattice, config.word_format, n, static_cast<uint32_t>(params.n_fail), params.demodulate,
                params.geometry_criterion,
                RecordLayout{config.memory.record_depth_words, config.memory.record_min_max, config.memory.record_order == "level",
                             params.shared_zeros}) {
        require_renderer_supports(renderer, params);
        require_level_zero_samples(lattice, params, n);
        store.enable_emitter_edges(params.emitter_edge_samples);
        const LinksConfig& lc = config.links;
        auto& pass_requests = sim.add_link<PassRequest>("pass_requests", lc.pass_requests);
        auto& fragments = sim.add_link<Fragment>("fragments", lc.fragments);
        auto& acc_req = sim.add_link<MemRequest>("accumulator.memory_requests", lc.memory_requests);
        auto& acc_resp = sim.add_link<MemResponse>("accumulator.memory_responses", lc.memory_responses);
        auto& ref_req = sim.add_link<MemRequest>("refiner.memory_requests", lc.memory_requests);
        auto& ref_resp = sim.add_link<MemResponse>("refiner.memory_responses", lc.memory_responses);
        auto& scan_req = sim.add_link<MemRequest>("scan_out.memory_requests", lc.memory_requests);
        auto& scan_resp = sim.add_link<MemResponse>("scan_out.memory_responses", lc.memory_responses);
        auto& pass_done = sim.add_link<PassDone>("pass_done", lc.control);
        auto& refine = sim.add_link<RefineCommand>("refine_commands", lc.control);
        auto& localized = sim.add_link<LocalizedPoint>("localized_points", lc.control);
        auto& failsafe = sim.add_link<FailsafeRequest>("failsafe_requests", lc.control);
        auto& level_done = sim.add_link<LevelDone>("level_done", lc.control);
        auto& level_done_display = sim.add_link<LevelDone>("level_done_display", lc.control);
        // ALGORITHM.md §9-§10: the primary pass feeds the G-buffer and the Z pyramid.
        const bool primary = params.primary_passes();
        Link<PrimaryFragment>* primary_fragments = nullptr;
        Link<PassDone>* geometry_done = nullptr;
        Link<MemRequest>* geo_req = nullptr;
        Link<MemResponse>* geo_resp = nullptr;
        if (primary) {
            primary_fragments = &sim.add_link<PrimaryFragment>("primary_fragments", lc.primary_fragments);
            geometry_done = &sim.add_link<PassDone>("geometry_done", lc.control);
            geo_req = &sim.add_link<MemRequest>("geometry.memory_requests", lc.memory_requests);
            geo_resp = &sim.add_link<MemResponse>("geometry.memory_responses", lc.memory_responses);
        }

        StatsRegistry& stats = sim.stats();
        // Pipeline order (producers first); the simulator ticks them in reverse.
        scheduler = &sim.add_unit<PassScheduler>("pass_scheduler", policy, lattice, drawn,
                                                 primary ? params.primary_spp : 0u, pass_requests, refine, pass_done,
                                                 geometry_done, failsafe, level_done, StatsScope(stats, "scheduler"));
        sim.add_unit<RendererPort>("renderer_port", config.renderer_port, timed, lattice, pass_requests, fragments,
                                   primary_fragments, params.demodulate, StatsScope(stats, "renderer"));
        if (primary) {
            GeometryBuilder& builder =
                sim.add_unit<GeometryBuilder>("geometry_builder", config.geometry, store, params.primary_spp, *primary_fragments,
                                              *geo_req, *geo_resp, *geometry_done, StatsScope(stats, "geometry"));
            if (params.emitter_edge_samples > 0) {  // the edge pixels, read off the finished G-buffer
                builder.set_edge_pass(scheduler->add_emitter_edge_pass(params.emitter_edge_samples, [this] {
                    std::vector<Pixel> pixels = emitter_edge_pixels(lattice, store.all_geometry());
                    store.set_edge_pixels(pixels);
                    return pixels;
                }));
            }
        }
        sim.add_unit<SampleAccumulator>("sample_accumulator", config.accumulator, store, fragments, acc_req, acc_resp,
                                        pass_done, StatsScope(stats, "accumulator"));
        sim.add_unit<Refiner>("refiner", config.refiner, params, store, refine, ref_req, ref_resp, localized, level_done,
                              level_done_display, StatsScope(stats, "refiner"));
        std::vector<uint32_t> localized_count;
        for (int l = 0; l <= lattice.levels(); ++l) localized_count.push_back(store.localized_count(l));
        sim.add_unit<FailsafeRequester>("failsafe_requester", config.failsafe, lattice, drawn, localized_count, localized,
                                        failsafe, StatsScope(stats, "failsafe"));
        scan_out = &sim.add_unit<ScanOut>("scan_out", config.scan_out, config.clock_mhz, store, level_done_display, scan_req,
                                          scan_resp, StatsScope(stats, "scan_out"));
        std::vector<PyramidMemory::Client> clients{{"accumulator", &acc_req, &acc_resp},
                                                   {"refiner", &ref_req, &ref_resp},
                                                   {"scan_out", &scan_req, &scan_resp}};
        if (primary) clients.push_back({"geometry", geo_req, geo_resp});
        for (const PyramidMemory::Client& c : clients) client_names.push_back(c.name);
        if (config.memory.sram.bytes > 0) {
            // The on-chip level store: the router sends each client's requests to the SRAM or
            // to the pyramid memory by address.
            const std::vector<AddressRange> on_chip = on_chip_ranges(store, lattice.levels(), config.memory.sram, StatsScope(stats, kLevelStoreScope));
            std::vector<MemoryRouter::Port> ports;
            std::vector<SramMemory::Client> sram_clients;
            std::vector<PyramidMemory::Client> memory_clients;
            for (const PyramidMemory::Client& c : clients) {
                MemoryRouter::Port p{c.name,
                                     c.requests,
                                     c.responses,
                                     &sim.add_link<MemRequest>(c.name + ".sram_requests", lc.memory_requests),
                                     &sim.add_link<MemResponse>(c.name + ".sram_responses", lc.memory_responses),
                                     &sim.add_link<MemRequest>(c.name + ".routed_requests", lc.memory_requests),
                                     &sim.add_link<MemResponse>(c.name + ".routed_responses", lc.memory_responses)};
                sram_clients.push_back({c.name, p.to_sram, p.from_sram});
                memory_clients.push_back({c.name, p.to_memory, p.from_memory});
                ports.push_back(p);
            }
            sim.add_unit<MemoryRouter>("memory_router", on_chip, ports);
            sim.add_unit<SramMemory>("level_store", config.memory.sram, sram_clients, StatsScope(stats, kLevelStoreScope));
            clients = memory_clients;
        }
        if (config.memory.cache.bytes > 0) {
            // The record cache: every access bound for the pyramid memory passes through it.
            std::vector<RecordCache::Client> cache_clients;
            std::vector<PyramidMemory::Client> memory_clients;
            for (const PyramidMemory::Client& c : clients) {
                RecordCache::Client k{c.name, c.requests, c.responses,
                                      &sim.add_link<MemRequest>(c.name + ".cache_misses", lc.memory_requests),
                                      &sim.add_link<MemResponse>(c.name + ".cache_fills", lc.memory_responses)};
                cache_clients.push_back(k);
                memory_clients.push_back({c.name, k.to_memory, k.from_memory});
            }
            cache = &sim.add_unit<RecordCache>("record_cache", config.memory.cache, cache_clients,
                                               StatsScope(stats, kRecordCacheScope));
            clients = memory_clients;
        }
        sim.add_unit<PyramidMemory>("pyramid_memory", config.memory, clients, StatsScope(stats, kPyramidMemoryScope),
                                    config.clock_mhz);
        stats.add_counter(std::string(kPyramidMemoryScope) + ".footprint_bytes") = store.footprint_bytes();
        sim.start();
    }

    Lattice lattice;
    HierarchicalParams params;
    ControllerConfig config;
    std::vector<uint32_t> n;
    std::vector<uint32_t> drawn;
    TimedRenderer timed;
    Simulator sim;
    PyramidStore store;
    PassScheduler* scheduler = nullptr;
    ScanOut* scan_out = nullptr;
    RecordCache* cache = nullptr;
    std::vector<std::string> client_names;  // the memories' clients
    bool ran = false;
};

Controller::Controller(Renderer& renderer, const Lattice& lattice, const HierarchicalParams& params,
                       const ControllerConfig& config, SchedulePolicy policy)
    : impl_(std::make_unique<Impl>(renderer, lattice, params, config, policy)) {}

Controller::~Controller() = default;

Simulator& Controller::simulator() { return impl_->sim; }
const PyramidStore& Controller::store() const { return impl_->store; }

ControllerResult Controller::run() {
    Impl& s = *impl_;
    if (s.ran) throw std::logic_error("Controller::run() called twice");
    s.ran = true;
    s.scheduler->on_pass_done = [this](const PassRequest& pass, uint64_t cycle) {
        if (on_pass_done) on_pass_done(pass, cycle, impl_->store);
    };
    s.scheduler->on_level_done = [this](int level, uint64_t cycle) {
        if (on_level_done) on_level_done(level, cycle, impl_->store);
    };
    s.scan_out->on_frame = [this](const Image& frame, int level, uint64_t cycle) {
        if (on_frame) on_frame(frame, level, cycle);
    };
    const auto start = Clock::now();
    const auto all_done = [&] {
        if (!s.scheduler->finished() || !s.scan_out->done()) return false;
        for (const auto& unit : s.sim.units()) {
            if (!unit->done()) return false;
        }
        return true;
    };
    uint64_t cycles = s.sim.run(all_done);
    if (s.cache != nullptr) {
        // The frame ends with the record cache's dirty lines written back to the memory.
        s.sim.stats().add_counter("cycles.before_flush") = cycles;
        s.cache->begin_flush();
        s.sim.rouse(*s.cache);
        cycles = s.sim.run(all_done);
    }
    const double wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    const Lattice& lattice = s.lattice;
    // Reconstruction has no default constructor (its Lattice); every other member is set below,
    // so a member added to it later needs no change here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
    Reconstruction r{.lattice = lattice};
#pragma GCC diagnostic pop
    r.n_per_level = s.n;
    r.padded = Image(lattice.padded_width(), lattice.padded_height());
    r.flags = s.store.flags();
    r.reasons = s.store.all_reasons();
    r.estimate = Image(lattice.padded_width(), lattice.padded_height());
    r.corrector = Image(lattice.padded_width(), lattice.padded_height());
    for (int y = 0; y < lattice.padded_height(); ++y) {
        for (int x = 0; x < lattice.padded_width(); ++x) r.corrector.at(x, y) = s.store.corrector(Pixel{x, y});
    }
    // E_l, min_l, max_l of every point of Λ_l, as the pyramid's level stores hold them.
    r.level_estimates.resize(s.n.size());
    for (int l = 0; l <= lattice.levels(); ++l) {
        if (!s.store.has_level_store(l)) continue;
        Reconstruction::LevelEstimates& level = r.level_estimates[static_cast<size_t>(l)];
        for (const Pixel& p : lattice.lattice_points(l)) {
            const SampleStatistics<float> e = s.store.at_level(p, l).statistics();
            level.mean.push_back(e.mean());
            level.min.push_back(e.min);
            level.max.push_back(e.max);
        }
    }
    r.samples.resize(static_cast<size_t>(lattice.padded_pixels()));
    if (s.params.primary_passes()) {
        r.geometry = s.store.all_geometry();
        r.z_pyramid = s.store.z_pyramid();
        r.primary_samples = static_cast<uint64_t>(s.params.primary_spp) * static_cast<uint64_t>(lattice.padded_pixels());
        for (size_t part = 0; part < kGeometryParts.size(); ++part) {
            r.geometry_parts[part] = s.sim.stats().get(std::string("localization.geometry.") + kGeometryParts[part].id);
        }
        r.surface_predictor = s.params.surface_predictor;
        if (s.params.surface_predictor) r.surface_predicted = s.sim.stats().get("localization.surface_predicted");
        if (s.params.emitter_edge_samples > 0) {
            for (int y = 0; y < lattice.padded_height(); ++y) {
                for (int x = 0; x < lattice.padded_width(); ++x) r.emitter_edge_pixels += s.store.is_edge({x, y}) ? 1 : 0;
            }
            r.primary_samples += r.emitter_edge_pixels * s.params.emitter_edge_samples;
        }
    }
    r.shared_zeros = s.params.shared_zeros;
    if (s.params.shared_zeros) r.zeros_exempted = s.sim.stats().get("localization.zeros_exempted");
    r.demodulated = s.params.demodulate;
    if (r.demodulated) r.reflected = Image(lattice.padded_width(), lattice.padded_height());
    for (int y = 0; y < lattice.padded_height(); ++y) {
        for (int x = 0; x < lattice.padded_width(); ++x) {
            const Pixel p{x, y};
            r.padded.at(x, y) = s.store.output(p);
            if (r.demodulated) r.reflected.at(x, y) = s.store.value(p);
            const uint32_t count = s.store.running(p).count;
            r.samples[lattice.padded_index(p)] = count;
            r.shaded_samples += count;
        }
    }
    // Samples drawn beyond the estimation passes: those of the masked passes.
    uint64_t estimation = 0;
    int64_t coarser = 0;
    for (int l = 0; l <= lattice.levels(); ++l) {
        estimation += static_cast<uint64_t>(lattice.points(l) - coarser) * s.drawn[static_cast<size_t>(l)];
        coarser = lattice.points(l);
    }
    r.failsafe_extra_samples = r.shaded_samples - estimation;
    s.sim.stats().add_counter("samples.shaded") = r.shaded_samples;
    s.sim.stats().add_counter("samples.failsafe_extra") = r.failsafe_extra_samples;
    add_memory_figures(s.config.memory, s.config.clock_mhz, cycles, s.client_names, s.sim.stats());
    ControllerResult out{std::move(r), Image(), cycles, s.sim.stats().get("cycles.reconstruction"), wall_seconds,
                         s.timed.seconds, s.sim.stats().to_json()};
    if (s.config.scan_out.enabled) out.display = s.scan_out->last_frame();
    return out;
}

nlohmann::json to_json(const HierarchicalParams& p) {
    nlohmann::json j = {{"spp", p.spp},
            {"alpha", p.alpha},
            {"levels", p.levels},
            {"n_fail", p.n_fail},
            {"thresholds", {p.thresholds[0], p.thresholds[1], p.thresholds[2]}},
            {"t1_scale", p.t1_scale},
            {"t2_scale", p.t2_scale},
            {"radiance_bound", p.radiance_bound},
            {"propagate_localization", p.propagate_localization},
            {"geometry_criterion", p.geometry_criterion},
            {"demodulate", p.demodulate},
            {"primary_spp", p.primary_passes() ? p.primary_spp : 0u},
            {"normal_threshold", p.normal_threshold},
            {"depth_threshold", p.depth_threshold}};
    if (p.surface_predictor) j["surface_predictor"] = true;  // (absent when off: the §9 configurations' hashes stay)
    if (p.power_of_two_levels) j["level_samples"] = "pow2";  // (absent for §3's formula, likewise)
    return j;
}

}  // namespace hab::ctl

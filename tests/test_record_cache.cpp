// The record cache (memory.cache, docs/controller.md#record-cache): its counts against a
// brute-force LRU model of the access trace, its latencies against the formula of the path a
// hit and a miss take, the bytes the memory sees, the end-of-frame flush, and the controller
// with it: the same pyramid as without it, less traffic, configuration errors by key.
#include <catch2/catch.hpp>

#include <map>
#include <random>
#include <string>
#include <vector>

#include "hw_model/controller/config.hpp"
#include "hw_model/controller/controller.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pyramid_memory.hpp"
#include "hw_model/controller/record_cache.hpp"
#include "hw_model/controller/simulator.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/memory_client.hpp"

using namespace hab;
using namespace hab::ctl;

namespace {

using hab::test::all_done;
using hab::test::MemoryClient;

struct CacheBench {
    Simulator sim;
    MemoryClient* client = nullptr;
    RecordCache* cache = nullptr;
    CacheBench(const CacheConfig& cache_config, const MemoryConfig& memory, std::vector<MemRequest> requests) {
        const LinkParams link{1, 1, 8};
        auto& req = sim.add_link<MemRequest>("requests", link);
        auto& resp = sim.add_link<MemResponse>("responses", link);
        auto& misses = sim.add_link<MemRequest>("misses", link);
        auto& fills = sim.add_link<MemResponse>("fills", LinkParams{1, 1, 256});
        client = &sim.add_unit<MemoryClient>("client", req, resp, std::move(requests), true);
        cache = &sim.add_unit<RecordCache>("cache", cache_config,
                                           std::vector<RecordCache::Client>{{"client", &req, &resp, &misses, &fills}},
                                           StatsScope(sim.stats(), "cache"));
        sim.add_unit<PyramidMemory>("memory", memory, std::vector<PyramidMemory::Client>{{"client", &misses, &fills}},
                                    StatsScope(sim.stats(), "memory"), 1000.0);
    }
    void run_and_flush() {
        sim.run([&] { return all_done(sim); }, 10000000);
        cache->begin_flush();
        sim.rouse(*cache);
        sim.run([&] { return all_done(sim); }, 10000000);
    }
    uint64_t stat(const std::string& name) const { return sim.stats().get(name); }
};

// The reference: set-associative LRU on lines, write-back, read-allocate, write-around.
struct LruModel {
    uint64_t sets, ways, line;
    struct Way {
        uint64_t tag;
        uint64_t used;
        bool dirty;
    };
    std::vector<std::vector<Way>> content;
    uint64_t clock = 0;
    std::map<std::string, uint64_t> n;
    uint64_t around_bytes = 0;
    LruModel(uint64_t s, uint64_t w, uint64_t l) : sets(s), ways(w), line(l), content(s) {}
    void access(const MemRequest& r) {
        const uint64_t end = r.address + r.bytes;
        for (uint64_t t = r.address / line; t <= (end - 1) / line; ++t) {
            auto& set = content[t % sets];
            Way* hit = nullptr;
            for (Way& w : set) hit = w.tag == t ? &w : hit;
            if (r.op == MemOp::write) {
                if (hit == nullptr) {
                    ++n["write_arounds"];
                    around_bytes += std::min(end, (t + 1) * line) - std::max(r.address, t * line);
                } else {
                    ++n["write_hits"];
                    hit->dirty = true;
                    hit->used = ++clock;
                }
                continue;
            }
            if (hit != nullptr) {
                ++n["read_hits"];
                hit->used = ++clock;
                continue;
            }
            ++n["read_misses"];
            if (set.size() == ways) {
                auto victim = set.begin();
                for (auto it = set.begin(); it != set.end(); ++it) victim = it->used < victim->used ? it : victim;
                if (victim->dirty) ++n["writebacks"];
                set.erase(victim);
            }
            set.push_back(Way{t, ++clock, false});
        }
    }
    uint64_t dirty() const {
        uint64_t d = 0;
        for (const auto& set : content) {
            for (const Way& w : set) d += w.dirty ? 1 : 0;
        }
        return d;
    }
};

CacheConfig small_cache() {
    CacheConfig c;
    c.bytes = 2048;  // 8 sets of 4 lines of 64 bytes
    c.line_bytes = 64;
    c.ways = 4;
    c.writeback_buffer = 4;
    return c;
}

}  // namespace

TEST_CASE("record cache: hits, misses, write-backs and write-arounds equal a brute-force LRU model of the trace",
          "[controller][cache]") {
    const CacheConfig config = small_cache();
    // Records of 48 bytes (some straddle two lines) over 4x the cache, reads and writes mixed,
    // with read-modify-writes of one record as the accumulator issues them.
    std::mt19937 random(7);
    std::vector<MemRequest> trace;
    for (uint32_t k = 0; k < 3000; ++k) {
        const uint64_t record = random() % (4 * config.bytes / 48);
        const uint64_t address = record * 48;
        const int kind = static_cast<int>(random() % 4);
        if (kind == 0) {
            trace.push_back(MemRequest{MemOp::write, address, 48, k});  // a scatter: written, never read first
        } else {
            trace.push_back(MemRequest{MemOp::read, address, 48, k});
            if (kind != 1) trace.push_back(MemRequest{MemOp::write, address, 48, k});
        }
    }
    LruModel model(config.bytes / (config.line_bytes * config.ways), config.ways, config.line_bytes);
    for (const MemRequest& r : trace) model.access(r);
    CacheBench bench(config, MemoryConfig{}, trace);
    bench.run_and_flush();
    CHECK(bench.client->response_cycles.size() == trace.size());
    for (const char* name : {"read_hits", "read_misses", "write_hits", "write_arounds", "writebacks"}) {
        INFO(name);
        CHECK(bench.stat(std::string("cache.") + name) == model.n[name]);
    }
    CHECK(model.n["writebacks"] > 0);
    CHECK(model.n["write_arounds"] > 0);
    CHECK(bench.stat("cache.merged_misses") == 0);  // one request at a time: no fill is ever shared
    CHECK(bench.stat("cache.flush_writebacks") == model.dirty());
    CHECK(bench.cache->dirty_lines() == 0);
    // The memory sees a line per fill and per write-back, and a write-around's own bytes.
    CHECK(bench.stat("memory.read_bytes") == model.n["read_misses"] * config.line_bytes);
    CHECK(bench.stat("memory.write_bytes") ==
          (model.n["writebacks"] + model.dirty()) * config.line_bytes + model.around_bytes);
    // The array's energy counts: reads and write-backs out of it, writes that land and fills in.
    uint64_t read_bytes = 0, write_bytes = 0;
    for (const MemRequest& r : trace) (r.op == MemOp::read ? read_bytes : write_bytes) += r.bytes;
    CHECK(bench.stat("cache.read_bytes") == read_bytes + (model.n["writebacks"] + model.dirty()) * config.line_bytes);
    CHECK(bench.stat("cache.write_bytes") ==
          write_bytes - model.around_bytes + model.n["read_misses"] * config.line_bytes);
}

TEST_CASE("record cache: a hit answers after hit_latency_cycles, a miss after the memory's line access too",
          "[controller][cache][timing]") {
    CacheConfig config = small_cache();
    MemoryConfig memory;  // flat: an isolated access of B bytes takes latency + ceil(B / width) - 1
    memory.latency_cycles = 20;
    memory.bytes_per_cycle = 32;
    for (const uint32_t hit_latency : {1u, 2u, 5u}) {
        INFO("hit latency " << hit_latency);
        config.hit_latency_cycles = hit_latency;
        // A miss, then a hit on the same line, then a write hit.
        CacheBench bench(config, memory, {MemRequest{MemOp::read, 128, 48, 0}, MemRequest{MemOp::read, 136, 8, 1},
                                          MemRequest{MemOp::write, 128, 48, 2}});
        bench.run_and_flush();
        const auto& issue = bench.client->issue_cycles;
        const auto& response = bench.client->response_cycles;
        // Every link has one cycle of latency. A hit: to the cache, its lookup latency, back.
        const uint64_t hit = 1 + hit_latency + 1;
        CHECK(response[1] - issue[1] == hit);
        CHECK(response[2] - issue[2] == hit);
        // A miss adds the fill: to the memory, its access of one line, back.
        const uint64_t line_access = memory.latency_cycles + (config.line_bytes + memory.bytes_per_cycle - 1) / memory.bytes_per_cycle - 1;
        CHECK(response[0] - issue[0] == hit + 1 + line_access + 1);
    }
}

TEST_CASE("record cache: a miss on a line being filled waits for that fill, at most `mshrs` lines fill at once",
          "[controller][cache]") {
    // A streaming client: every request as fast as the link takes it, reads of lines 0, 0, 1, 2, 3.
    CacheConfig config = small_cache();
    config.mshrs = 2;
    MemoryConfig memory;
    memory.latency_cycles = 50;
    std::vector<MemRequest> requests;
    for (const uint64_t line : {0, 0, 1, 2, 3}) requests.push_back(MemRequest{MemOp::read, line * 64, 16, 0});
    Simulator sim;
    const LinkParams link{1, 1, 8};
    auto& req = sim.add_link<MemRequest>("requests", link);
    auto& resp = sim.add_link<MemResponse>("responses", LinkParams{1, 1, 64});
    auto& misses = sim.add_link<MemRequest>("misses", link);
    auto& fills = sim.add_link<MemResponse>("fills", LinkParams{1, 1, 64});
    sim.add_unit<MemoryClient>("client", req, resp, requests);
    sim.add_unit<RecordCache>("cache", config, std::vector<RecordCache::Client>{{"client", &req, &resp, &misses, &fills}},
                              StatsScope(sim.stats(), "cache"));
    sim.add_unit<PyramidMemory>("memory", memory, std::vector<PyramidMemory::Client>{{"client", &misses, &fills}},
                                StatsScope(sim.stats(), "memory"), 1000.0);
    sim.run([&] { return all_done(sim); }, 100000);
    CHECK(sim.stats().get("cache.read_misses") == 4);
    CHECK(sim.stats().get("cache.merged_misses") == 1);  // the second read of line 0
    CHECK(sim.stats().get("cache.fills") == 4);
    // Lines 2 and 3 wait for the first two fills to land.
    CHECK(sim.stats().get("cache.mshr_stall_cycles") > 0);
    CHECK(sim.stats().get("cache.mshr_stall_cycles") == sim.stats().get("cache.resource_stall_cycles"));
}

TEST_CASE("record cache: the controller's pyramid is unchanged and its DRAM traffic falls, tile order more so",
          "[controller][cache]") {
    auto renderer = hab::make_analytic_scene(
        "softshadow", hab::make_sampler(hab::SamplerKind::sobol, 1, hab::find_analytic_scene("softshadow").info.sample_dimensions));
    const hab::Lattice lattice(64, 48, 4);
    HierarchicalParams p;
    p.levels = 4;
    p.spp = 8;
    p.n_fail = 8;
    ControllerConfig plain;
    plain.scan_out.enabled = false;
    plain.memory.kind = "dram";
    plain.memory.dram = dram_preset("lpddr4-3200");
    ControllerConfig cached = plain;
    cached.memory.cache.bytes = 16384;  // a fifth of the 64x48 running records
    ControllerConfig tiled = cached;
    tiled.renderer_port.order = "tile";
    tiled.renderer_port.tile_points = 8;
    tiled.renderer_port.tile_samples = 8;
    const auto run = [&](const ControllerConfig& c) { return Controller(*renderer, lattice, p, c).run(); };
    const ControllerResult a = run(plain), b = run(cached), t = run(tiled);
    CHECK(b.reconstruction.padded == a.reconstruction.padded);
    CHECK(t.reconstruction.padded == a.reconstruction.padded);
    CHECK(t.reconstruction.flags == a.reconstruction.flags);
    const auto bytes = [](const ControllerResult& r) {
        return r.stats.at("dram.bytes_read").get<uint64_t>() + r.stats.at("dram.bytes_written").get<uint64_t>();
    };
    CHECK(bytes(b) < bytes(a));
    CHECK(bytes(t) < bytes(b));
    CHECK(!a.stats.contains("cache.read_hits"));
    // A cache that holds every record evicts nothing: each line is filled once, and what is
    // dirty at the end is written back by the flush, after the last unit is done, in the frame.
    ControllerConfig whole = tiled;
    whole.memory.cache.bytes = 4 << 20;
    const ControllerResult w = run(whole);
    CHECK(w.reconstruction.padded == a.reconstruction.padded);
    const auto stat = [&](const char* name) { return w.stats.at(name).get<uint64_t>(); };
    CHECK(stat("cache.writebacks") == 0);
    CHECK(stat("cache.flush_writebacks") > 0);
    CHECK(stat("dram.bytes_read") == stat("cache.fills") * 64);
    CHECK(stat("cycles.before_flush") < w.cycles);
    // Its array's energy is in the frame's total.
    const double cache_pj = t.stats.at("energy_pj.cache.total").get<double>();
    CHECK(cache_pj > 0);
    CHECK(t.stats.at("energy_pj.total").get<double>() ==
          Approx(t.stats.at("energy_pj.dram.total").get<double>() + cache_pj).epsilon(1e-12));
}

TEST_CASE("record cache and tile order: configured by key, refused by key", "[controller][cache][config]") {
    const auto refused = [](const char* text) { return config_from_json(nlohmann::json::parse(text), "bad.json"); };
    CHECK_THROWS_WITH(refused(R"({"memory": {"cache": {"bytes": 1000}}})"),
                      Catch::Contains("bad.json: memory.cache.bytes") && Catch::Contains("whole number of sets"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"cache": {"bytes": 4096, "ways": 0}}})"), Catch::Contains("memory.cache.ways"));
    CHECK_THROWS_WITH(refused(R"({"renderer_port": {"order": "zigzag"}})"),
                      Catch::Contains("renderer_port.order") && Catch::Contains("sample, tile"));
    const ControllerConfig c = config_from_json(
        nlohmann::json::parse(R"({"memory": {"cache": {"bytes": 8192, "ways": 2}}, "renderer_port": {"order": "tile"}})"), "c.json");
    CHECK(c.memory.cache.bytes == 8192);
    CHECK(to_json(c)["memory"]["cache"]["ways"] == 2);
    CHECK(to_json(c)["renderer_port"]["order"] == "tile");
    CHECK(config_from_json(to_json(c), "again.json").memory.cache.ways == 2);
    // Off by default, and the defaults' resolved configuration (so its hash) does not name them.
    CHECK(!to_json(ControllerConfig{})["memory"].contains("cache"));
    CHECK(!to_json(ControllerConfig{})["renderer_port"].contains("order"));
}

#pragma once
// The controller's hardware configuration: read from a JSON file whose every key names its
// unit (latency_cycles, bytes_per_cycle, clock_mhz, …). Unknown keys and values out of range
// are errors naming the key and the file. Defaults: docs/controller.md and
// hw_model/controller/default_config.json (which lists every key with its default).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "hw_model/controller/dram_timing.hpp"
#include "hw_model/controller/link.hpp"
#include "hw_model/controller/word_format.hpp"

namespace hab::ctl {

// The on-chip level store (docs/controller.md#on-chip-level-store): an SRAM holding the records
// of whichever levels fit, by `policy`; 0 bytes: none (every record in the pyramid memory).
struct SramConfig {
    uint64_t bytes = 0;
    uint32_t ports = 2;                   // requests started per cycle
    uint32_t banks = 8;
    uint32_t latency_cycles = 2;          // accept -> response pushed, one beat
    uint32_t bytes_per_cycle = 32;        // a port's width: one beat
    uint32_t bank_interleave_bytes = 32;
    std::string policy = "coarsest-first";  // or "fill": every level that fits, coarse to fine
    // Energy per bit read and written (memory_energy.hpp); 0: Horowitz's figure for `bytes`.
    double read_pj_per_bit = 0;
    double write_pj_per_bit = 0;
};

struct MemoryConfig {
    // "flat": the banked memory below (latency, bus, bank conflicts); "dram": DramTiming with
    // `dram` (channels, ranks, banks, rows, open pages, refresh: docs/controller.md#dram).
    std::string kind = "flat";
    DramConfig dram;
    SramConfig sram;
    // The record layout: false drops the 8 bytes of depth min/max each record carries from the
    // model's first layout (nothing reads them; criterion 4 reads the Z pyramid).
    bool record_depth_words = true;
    // false: records without the per-channel min and max (6 words); only for m = 0, the
    // accumulation buffer, which makes no decisions (refused otherwise when the run starts).
    bool record_min_max = true;
    // The order of the per-pixel regions: "raster", or "level" (the points of Λ_0 first, then
    // Λ_1 \ Λ_0, …: a level's points one slice each, so an on-chip level store can hold them).
    std::string record_order = "raster";
    uint32_t banks = 8;
    uint32_t latency_cycles = 20;         // accept -> response pushed, for one beat
    uint32_t bytes_per_cycle = 64;        // data bus width: one beat
    uint32_t bank_busy_cycles = 2;        // a bank accepts a new access this many cycles after the last
    uint32_t bank_interleave_bytes = 64;  // consecutive blocks of this size go to consecutive banks
};

struct RendererPortConfig {
    uint32_t fragments_per_cycle = 4;
    uint32_t submission_setup_cycles = 64;  // per geometry submission (one sample index of a pass)
};

struct AccumulatorConfig {
    uint32_t max_outstanding = 64;  // read-modify-writes in flight
};

// GeometryBuilder (ALGORITHM.md §9): the G-buffer and the Z pyramid.
struct GeometryConfig {
    uint32_t max_outstanding = 64;        // read-modify-writes, or points being built, in flight
    uint32_t compute_latency_cycles = 4;  // one aggregate (a pixel's finish, a Z_l record)
};

struct RefinerConfig {
    uint32_t max_outstanding_points = 16;
    uint32_t compute_latency_cycles = 8;  // predictor, corrector, criteria, decision
};

struct FailsafeConfig {
    uint32_t cycles_per_tile = 1;  // per tile of the mask hierarchy that holds a pending point
};

struct ScanOutConfig {
    bool enabled = true;
    double pixel_clock_mhz = 148.5;
    uint32_t max_outstanding = 16;
};

struct LinksConfig {
    LinkParams pass_requests{1, 1, 4};
    LinkParams fragments{1, 4, 16};
    LinkParams primary_fragments{1, 4, 16};
    LinkParams memory_requests{1, 1, 8};
    LinkParams memory_responses{1, 1, 256};
    LinkParams control{1, 1, 8};
};

struct ControllerConfig {
    double clock_mhz = 1000.0;
    WordFormat word_format = WordFormat::fp32();
    MemoryConfig memory;
    RendererPortConfig renderer_port;
    AccumulatorConfig accumulator;
    GeometryConfig geometry;
    RefinerConfig refiner;
    FailsafeConfig failsafe;
    ScanOutConfig scan_out;
    LinksConfig links;
    uint64_t watchdog_cycles = 1000000;
};

// Parses `json` (keys absent take their defaults). `source` names the file in messages.
// Throws std::invalid_argument "<source>: <key.path>: <problem>".
ControllerConfig config_from_json(const nlohmann::json& json, const std::string& source);
// Reads and parses a file; throws std::runtime_error when it cannot be read or is not JSON,
// std::invalid_argument for a bad key or value.
ControllerConfig load_config(const std::string& path);
// The full resolved configuration (every key).
nlohmann::json to_json(const ControllerConfig& config);
// FNV-1a 64 of the canonical dump of `json` (sorted keys, no spaces), as 16 hex digits.
std::string config_hash(const nlohmann::json& json);

}  // namespace hab::ctl

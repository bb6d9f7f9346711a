#pragma once
// The controller's hardware configuration: read from a JSON file whose every key names its
// unit (latency_cycles, bytes_per_cycle, clock_mhz, …). Each unit declares its own keys, with
// their defaults, ranges and meanings, beside its struct in its own file (parameters.hpp);
// the parser, the resolved configuration, default_config.json and docs/controller.md's table
// all come from those declarations. Unknown keys and values out of range are errors naming the
// key and the file.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "hw_model/controller/failsafe_requester.hpp"
#include "hw_model/controller/geometry_builder.hpp"
#include "hw_model/controller/link.hpp"
#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/pyramid_memory.hpp"
#include "hw_model/controller/refiner.hpp"
#include "hw_model/controller/renderer_port.hpp"
#include "hw_model/controller/sample_accumulator.hpp"
#include "hw_model/controller/scan_out.hpp"
#include "hw_model/controller/word_format.hpp"

namespace hab::ctl {

struct LinksConfig {
    LinkParams pass_requests{1, 1, 4};
    LinkParams fragments{1, 4, 16};
    LinkParams primary_fragments{1, 4, 16};
    LinkParams memory_requests{1, 1, 8};
    LinkParams memory_responses{1, 1, 256};
    LinkParams control{1, 1, 8};
};
void declare_parameters(Parameters<LinksConfig>& p);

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
void declare_parameters(Parameters<ControllerConfig>& p);

// Parses `json` (keys absent take their defaults). `source` names the file in messages.
// Throws std::invalid_argument "<source>: <key.path>: <problem>".
ControllerConfig config_from_json(const nlohmann::json& json, const std::string& source);
// Reads and parses a file; throws std::runtime_error when it cannot be read or is not JSON,
// std::invalid_argument for a bad key or value.
ControllerConfig load_config(const std::string& path);
// The full resolved configuration (every key).
nlohmann::json to_json(const ControllerConfig& config);
// Every key's row of the parameter table, in declaration order (`hab config --markdown`).
std::vector<ParameterRow> parameter_rows();
// FNV-1a 64 of the canonical dump of `json` (sorted keys, no spaces), as 16 hex digits.
std::string config_hash(const nlohmann::json& json);

}  // namespace hab::ctl

#pragma once
// `hab sweep`: a grid of `hab render` runs read from a JSON sweep file, run as subprocesses
// (so every row's command is exactly what produced it), against cached masters.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hab::cli {

struct MasterSpec {
    uint32_t spp = 2500;
    std::string sampler = "sobol";
    uint64_t seed = 1000003;
    // "hab" (hab master: per-pixel streams, ray-cast shadows) or "mitsuba" (Mitsuba 3's
    // direct integrator, tools/mitsuba_master.py: the built-in Cornell box only).
    std::string renderer = "hab";
};

// One `hab render` run of the grid: its option values as the command line spells them.
struct SweepRun {
    size_t index = 0;
    std::vector<std::pair<std::string, std::string>> options;  // ("--scene", "softshadow"), …
    std::string value(const std::string& option) const;        // "" when absent
};

struct SweepPlan {
    std::string file;
    std::string hash;  // of the canonical sweep file: rows of different sweeps never mix
    MasterSpec master;
    std::vector<SweepRun> runs;
};

// Reads and expands a sweep file. Throws UsageError naming the file and the key for an
// unknown key, a value of the wrong type, or an empty list.
SweepPlan read_sweep_plan(const std::string& path);

// "i/n": this shard runs the runs whose index % n == i.
struct Shard {
    size_t index = 0;
    size_t count = 1;
};
Shard parse_shard(const std::string& text);

// Result rows, one per run: the run's options, what it measured, and the command.
using SweepRow = nlohmann::ordered_json;

// The results file: {"sweep": hash, "file": …, "shard": "i/n", "rows": […]} sorted by index.
nlohmann::ordered_json results_document(const SweepPlan& plan, const Shard& shard, std::vector<SweepRow> rows);
// Joins the results of every shard of one sweep. Throws std::runtime_error naming the file for
// results of another sweep, a run present twice, or runs missing.
nlohmann::ordered_json merge_results(const std::vector<std::string>& paths);
// The rows as CSV: a header of every key, one line per row, fields quoted where needed.
std::string rows_to_csv(const nlohmann::ordered_json& rows);

}  // namespace hab::cli

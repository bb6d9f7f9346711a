#include "cli/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/report.hpp"

namespace hab::cli {
namespace {

using json = nlohmann::json;

// The sweep file's keys, in the order the grid nests them (outermost first), and which
// methods each applies to (empty: every method).
struct KeySpec {
    const char* key;
    std::vector<std::string> methods;
};
const std::vector<KeySpec>& grid_keys() {
    static const std::vector<KeySpec> keys = {
        {"scene", {}},
        {"width", {}},
        {"height", {}},
        {"sampler", {}},
        {"method", {}},
        // "controller": the hierarchical method run through the cycle-level model (`hab sim`).
        {"splitting", {"hierarchical", "accum", "independent", "adaptive"}},
        {"shadow-resolution", {"hierarchical", "accum", "controller"}},  // the shared-stream methods
        {"coarse-shadow-resolution", {"hierarchical", "controller"}},  // only their coarse levels
        {"alpha", {"hierarchical", "controller"}},
        {"levels", {"hierarchical", "controller"}},
        {"level-samples", {"hierarchical", "controller"}},  // hab's extension of §3
        {"nfail", {"hierarchical", "controller"}},
        {"thresholds", {"hierarchical", "adaptive", "controller"}},
        {"t1-scale", {"hierarchical", "controller"}},
        {"t2-scale", {"hierarchical", "controller"}},
        {"lmax", {"hierarchical", "controller"}},
        {"propagate-localization", {"hierarchical", "controller"}},
        {"paper", {"hierarchical", "controller"}},
        {"geometry-criterion", {"hierarchical", "controller"}},  // ALGORITHM.md §9-§10
        {"surface-predictor", {"hierarchical", "controller"}},   // hab's extension of §9
        {"shared-zeros", {"hierarchical", "controller"}},        // hab's extension of criterion 3
        {"demodulate", {"hierarchical", "accum", "controller"}},
        {"primary-spp", {"hierarchical", "accum", "controller"}},
        {"tn", {"hierarchical", "controller"}},
        {"tz", {"hierarchical", "controller"}},
        {"emitter-edge-samples", {"hierarchical", "accum", "controller"}},  // hab's extension of §10
        {"precision", {"hierarchical"}},
        {"hierarchy", {"hierarchical"}},
        {"hw", {"controller"}},
        {"schedule", {"controller"}},
        {"spp", {}},
        {"seed", {}},
    };
    return keys;
}

UsageError sweep_error(const std::string& file, const std::string& key, const std::string& problem) {
    return UsageError(fmt::format("sweep file '{}': {}: {}", file, key, problem));
}

// A JSON scalar as the command line spells it.
std::string option_text(const json& value, const std::string& file, const std::string& key) {
    if (value.is_string()) return value.get<std::string>();
    if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
    if (value.is_number_integer() || value.is_number_unsigned()) return value.dump();
    if (value.is_number_float()) return format_number(value.get<double>());
    throw sweep_error(file, key, "values must be strings, numbers or booleans, got " + value.dump());
}

// The keys that are flags of the command line: true gives --<key>; false leaves it out, or,
// for the switches that are on by default, gives --no-<key>.
bool is_flag(const std::string& key) {
    return key == "propagate-localization" || key == "geometry-criterion" || key == "surface-predictor" ||
           key == "shared-zeros" || key == "demodulate" || key == "paper";
}
bool has_negation(const std::string& key) {
    return key == "geometry-criterion" || key == "surface-predictor" || key == "shared-zeros" || key == "demodulate";
}

std::vector<std::string> values_of(const json& doc, const KeySpec& spec, const std::string& file) {
    if (!doc.contains(spec.key)) return {};
    const json& v = doc.at(spec.key);
    std::vector<std::string> out;
    if (v.is_array()) {
        if (v.empty()) throw sweep_error(file, spec.key, "an empty list gives no runs");
        for (const json& item : v) out.push_back(option_text(item, file, spec.key));
    } else {
        out.push_back(option_text(v, file, spec.key));
    }
    if (is_flag(spec.key)) {
        for (const std::string& s : out) {
            if (s != "true" && s != "false") throw sweep_error(file, spec.key, "must be true or false, got " + s);
        }
    }
    return out;
}

void expand(const json& doc, const std::string& file, size_t key_index, std::vector<std::pair<std::string, std::string>>& current,
            std::vector<SweepRun>& runs) {
    const auto& keys = grid_keys();
    if (key_index == keys.size()) {
        runs.push_back(SweepRun{runs.size(), current});
        return;
    }
    const KeySpec& spec = keys[key_index];
    const std::vector<std::string> values = values_of(doc, spec, file);
    std::string method;
    for (const auto& [option, value] : current) {
        if (option == "--method") method = value;
    }
    const bool applies = spec.methods.empty() || std::find(spec.methods.begin(), spec.methods.end(), method) != spec.methods.end();
    if (values.empty() || !applies) {
        expand(doc, file, key_index + 1, current, runs);
        return;
    }
    for (const std::string& value : values) {
        if (is_flag(spec.key) && value == "false") {
            if (has_negation(spec.key)) {
                current.emplace_back(std::string("--no-") + spec.key, "");
                expand(doc, file, key_index + 1, current, runs);
                current.pop_back();
            } else {
                expand(doc, file, key_index + 1, current, runs);  // the flag is simply absent
            }
            continue;
        }
        current.emplace_back(std::string("--") + spec.key, is_flag(spec.key) ? "" : value);
        expand(doc, file, key_index + 1, current, runs);
        current.pop_back();
    }
}

json read_json_file(const std::string& path, const char* what) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(fmt::format("{} '{}' cannot be read", what, path));
    try {
        return json::parse(in);
    } catch (const json::parse_error& error) {
        throw UsageError(fmt::format("{} '{}' is not valid JSON: {}", what, path, error.what()));
    }
}

std::string csv_field(const nlohmann::ordered_json& value) {
    std::string text = value.is_string() ? value.get<std::string>() : value.is_null() ? "" : value.dump();
    if (text.find_first_of(",\"\n") == std::string::npos) return text;
    std::string quoted = "\"";
    for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
    return quoted + "\"";
}

}  // namespace

std::string SweepRun::value(const std::string& option) const {
    for (const auto& [name, v] : options) {
        if (name == option) return v;
    }
    return "";
}

SweepPlan read_sweep_plan(const std::string& path) {
    const json doc = read_json_file(path, "sweep file");
    if (!doc.is_object()) throw sweep_error(path, "(top level)", "must be a JSON object");
    std::set<std::string> known{"master"};
    for (const KeySpec& spec : grid_keys()) known.insert(spec.key);
    for (const auto& [key, value] : doc.items()) {
        if (!known.count(key)) {
            std::string list;
            for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
            throw sweep_error(path, key, "unknown key (known: " + list + ")");
        }
    }
    for (const char* required : {"method", "spp"}) {
        if (!doc.contains(required)) throw sweep_error(path, required, "missing (a sweep needs methods and spp)");
    }
    SweepPlan plan;
    plan.file = path;
    plan.hash = fnv1a_hex(doc.dump());
    if (doc.contains("master")) {
        const json& m = doc.at("master");
        if (!m.is_object()) throw sweep_error(path, "master", "must be an object {spp, sampler, seed}");
        for (const auto& [key, value] : m.items()) {
            if (key == "spp" && value.is_number_unsigned() && value.get<uint64_t>() >= 2 && value.get<uint64_t>() % 2 == 0 &&
                value.get<uint64_t>() < (uint64_t{1} << 31)) {
                plan.master.spp = value.get<uint32_t>();
            } else if (key == "sampler" && value.is_string()) {
                plan.master.sampler = value.get<std::string>();
            } else if (key == "seed" && value.is_number_unsigned()) {
                plan.master.seed = value.get<uint64_t>();
            } else if (key == "renderer" && value.is_string() &&
                       (value.get<std::string>() == "hab" || value.get<std::string>() == "mitsuba")) {
                plan.master.renderer = value.get<std::string>();
            } else {
                throw sweep_error(path, "master." + key,
                                  "expected spp (an even whole number >= 2: the master is two halves), sampler "
                                  "(a name), seed (a whole number) or renderer (hab or mitsuba), got " + value.dump());
            }
        }
    }
    std::vector<std::pair<std::string, std::string>> current;
    expand(doc, path, 0, current, plan.runs);
    return plan;
}

Shard parse_shard(const std::string& text) {
    const size_t slash = text.find('/');
    Shard shard;
    try {
        if (slash == std::string::npos) throw std::invalid_argument("no slash");
        size_t used = 0;
        shard.index = std::stoul(text.substr(0, slash), &used);
        if (used != slash) throw std::invalid_argument("index");
        shard.count = std::stoul(text.substr(slash + 1), &used);
        if (used != text.size() - slash - 1) throw std::invalid_argument("count");
    } catch (const std::exception&) {
        throw UsageError("--shard '" + text + "': expected i/n with whole numbers, e.g. 0/4");
    }
    if (shard.count == 0 || shard.index >= shard.count) {
        throw UsageError("--shard '" + text + "': needs n >= 1 and 0 <= i < n");
    }
    return shard;
}

nlohmann::ordered_json results_document(const SweepPlan& plan, const Shard& shard, std::vector<SweepRow> rows) {
    std::sort(rows.begin(), rows.end(), [](const SweepRow& a, const SweepRow& b) { return a["index"] < b["index"]; });
    nlohmann::ordered_json doc;
    doc["sweep"] = plan.hash;
    doc["file"] = plan.file;
    doc["runs"] = plan.runs.size();
    doc["shard"] = fmt::format("{}/{}", shard.index, shard.count);
    doc["rows"] = std::move(rows);
    return doc;
}

nlohmann::ordered_json merge_results(const std::vector<std::string>& paths) {
    if (paths.empty()) throw UsageError("--merge: name the results files of the shards");
    std::string hash, file;
    size_t runs = 0;
    std::map<size_t, SweepRow> rows;
    for (const std::string& path : paths) {
        std::ifstream in(path);
        if (!in) throw std::runtime_error(fmt::format("results file '{}' cannot be read", path));
        nlohmann::ordered_json doc;
        try {
            doc = nlohmann::ordered_json::parse(in);
            if (hash.empty()) {
                hash = doc.at("sweep").get<std::string>();
                file = doc.at("file").get<std::string>();
                runs = doc.at("runs").get<size_t>();
            } else if (doc.at("sweep").get<std::string>() != hash) {
                throw std::runtime_error("it holds results of another sweep (" + doc.at("sweep").get<std::string>() +
                                         ", not " + hash + ")");
            }
            for (const auto& row : doc.at("rows")) {
                const size_t index = row.at("index").get<size_t>();
                if (!rows.emplace(index, row).second) throw std::runtime_error(fmt::format("run {} appears twice", index));
            }
        } catch (const std::exception& error) {
            throw std::runtime_error(fmt::format("results file '{}': {}", path, error.what()));
        }
    }
    std::vector<size_t> missing;
    for (size_t i = 0; i < runs; ++i) {
        if (!rows.count(i)) missing.push_back(i);
    }
    if (!missing.empty()) {
        throw std::runtime_error(fmt::format("--merge: {} of {} runs are missing (first: run {}); merge every shard",
                                             missing.size(), runs, missing.front()));
    }
    nlohmann::ordered_json doc;
    doc["sweep"] = hash;
    doc["file"] = file;
    doc["runs"] = runs;
    doc["shard"] = "0/1";
    doc["rows"] = nlohmann::ordered_json::array();
    for (auto& [index, row] : rows) doc["rows"].push_back(std::move(row));
    return doc;
}

std::string rows_to_csv(const nlohmann::ordered_json& rows) {
    std::vector<std::string> columns;
    for (const auto& row : rows) {
        for (const auto& [key, value] : row.items()) {
            if (std::find(columns.begin(), columns.end(), key) == columns.end()) columns.push_back(key);
        }
    }
    std::ostringstream out;
    for (size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c];
    out << "\n";
    for (const auto& row : rows) {
        for (size_t c = 0; c < columns.size(); ++c) {
            out << (c ? "," : "") << (row.contains(columns[c]) ? csv_field(row.at(columns[c])) : "");
        }
        out << "\n";
    }
    return out.str();
}

}  // namespace hab::cli

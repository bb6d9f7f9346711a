#include "hw_model/controller/config.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "hw_model/controller/memory_energy.hpp"

namespace hab::ctl {
namespace {

class Reader {
public:
    Reader(const nlohmann::json& json, std::string source, std::string path)
        : json_(json), source_(std::move(source)), path_(std::move(path)) {
        if (!json_.is_object()) fail(path_.empty() ? "the configuration" : path_, "must be a JSON object");
    }

    [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
        throw std::invalid_argument(source_ + ": " + key + ": " + problem);
    }
    std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

    const nlohmann::json* find(const std::string& key) {
        known_.insert(key);
        const auto it = json_.find(key);
        return it == json_.end() ? nullptr : &*it;
    }

    void read(const std::string& key, uint32_t& value, uint64_t min, uint64_t max) {
        uint64_t v = value;
        read_u64(key, v, min, max);
        value = static_cast<uint32_t>(v);
    }
    void read_u64(const std::string& key, uint64_t& value, uint64_t min, uint64_t max) {
        const nlohmann::json* j = find(key);
        if (j == nullptr) return;
        if (!j->is_number_integer() && !j->is_number_unsigned()) fail(key_path(key), "must be a whole number");
        if (j->is_number_integer() && j->get<int64_t>() < 0) {
            fail(key_path(key), fmt::format("must be in [{}, {}], got {}", min, max, j->get<int64_t>()));
        }
        const uint64_t v = j->get<uint64_t>();
        if (v < min || v > max) fail(key_path(key), fmt::format("must be in [{}, {}], got {}", min, max, v));
        value = v;
    }
    void read(const std::string& key, double& value, double min, double max) {
        const nlohmann::json* j = find(key);
        if (j == nullptr) return;
        if (!j->is_number()) fail(key_path(key), "must be a number");
        const double v = j->get<double>();
        if (!std::isfinite(v) || v < min || v > max) fail(key_path(key), fmt::format("must be in [{}, {}], got {}", min, max, v));
        value = v;
    }
    void read(const std::string& key, bool& value) {
        const nlohmann::json* j = find(key);
        if (j == nullptr) return;
        if (!j->is_boolean()) fail(key_path(key), "must be true or false");
        value = j->get<bool>();
    }
    void read(const std::string& key, std::string& value) {
        const nlohmann::json* j = find(key);
        if (j == nullptr) return;
        if (!j->is_string()) fail(key_path(key), "must be a string");
        value = j->get<std::string>();
    }
    // An array of numbers in [min, max]; false when absent.
    bool read_numbers(const std::string& key, std::vector<double>& values, double min, double max) {
        const nlohmann::json* j = find(key);
        if (j == nullptr) return false;
        if (!j->is_array() || j->empty()) fail(key_path(key), "must be a non-empty array of numbers");
        values.clear();
        for (const nlohmann::json& e : *j) {
            if (!e.is_number()) fail(key_path(key), "must be a non-empty array of numbers");
            const double v = e.get<double>();
            if (!std::isfinite(v) || v < min || v > max) {
                fail(key_path(key), fmt::format("every entry must be in [{}, {}], got {}", min, max, v));
            }
            values.push_back(v);
        }
        return true;
    }
    // A nested object, or nullptr when absent.
    const nlohmann::json* object(const std::string& key) {
        const nlohmann::json* j = find(key);
        if (j != nullptr && !j->is_object()) fail(key_path(key), "must be a JSON object");
        return j;
    }
    void finish() const {
        for (auto it = json_.begin(); it != json_.end(); ++it) {
            if (known_.count(it.key()) == 0) {
                std::string known;
                for (const std::string& k : known_) known += (known.empty() ? "" : ", ") + k;
                fail(key_path(it.key()), "unknown key (known here: " + known + ")");
            }
        }
    }
    const std::string& source() const { return source_; }

private:
    const nlohmann::json& json_;
    std::string source_;
    std::string path_;
    std::set<std::string> known_;
};

constexpr uint64_t kMaxCount = 1u << 20;

void read_link(Reader& parent, const std::string& key, LinkParams& link) {
    const nlohmann::json* j = parent.object(key);
    if (j == nullptr) return;
    Reader r(*j, parent.source(), parent.key_path(key));
    r.read("latency_cycles", link.latency_cycles, 1, kMaxCount);
    r.read("items_per_cycle", link.items_per_cycle, 1, 1024);
    r.read("capacity", link.capacity, 1, kMaxCount);
    r.finish();
}

// memory.dram.power: per supply rail its volts ("vdd") and currents in mA, one array entry per
// rail; each key given replaces that figure of every rail. A "vdd" of another length than the
// preset's replaces the rails, and then every current must be given.
const std::pair<const char*, double DramSupply::*> kDramCurrents[] = {
    {"idd0", &DramSupply::idd0},   {"idd2n", &DramSupply::idd2n}, {"idd3n", &DramSupply::idd3n},
    {"idd4r", &DramSupply::idd4r}, {"idd4w", &DramSupply::idd4w}, {"idd5", &DramSupply::idd5}};

void read_dram_power(const nlohmann::json& json, const std::string& source, DramConfig& m) {
    Reader r(json, source, "memory.dram.power");
    std::vector<double> values;
    bool new_rails = false;
    if (r.read_numbers("vdd", values, 1e-3, 100)) {
        new_rails = values.size() != m.supplies.size();
        if (new_rails) m.supplies.assign(values.size(), DramSupply{});
        for (size_t i = 0; i < values.size(); ++i) m.supplies[i].volts = values[i];
    }
    for (const auto& [key, field] : kDramCurrents) {
        if (!r.read_numbers(key, values, 0, 1e6)) {
            if (new_rails) r.fail(r.key_path(key), "must be given: \"vdd\" names another number of supplies than the preset");
            continue;
        }
        if (values.size() != m.supplies.size()) {
            r.fail(r.key_path(key), fmt::format("has {} entries for {} supplies (one per entry of \"vdd\")", values.size(),
                                                m.supplies.size()));
        }
        for (size_t i = 0; i < values.size(); ++i) m.supplies[i].*field = values[i];
    }
    r.finish();
}

nlohmann::json dram_power_json(const DramConfig& m) {
    nlohmann::json out = nlohmann::json::object();
    for (const DramSupply& s : m.supplies) out["vdd"].push_back(s.volts);
    for (const auto& [key, field] : kDramCurrents) {
        for (const DramSupply& s : m.supplies) out[key].push_back(s.*field);
    }
    return out;
}

nlohmann::json link_json(const LinkParams& l) {
    return {{"latency_cycles", l.latency_cycles}, {"items_per_cycle", l.items_per_cycle}, {"capacity", l.capacity}};
}

}  // namespace

ControllerConfig config_from_json(const nlohmann::json& json, const std::string& source) {
    ControllerConfig c;
    Reader top(json, source, "");
    top.read("clock_mhz", c.clock_mhz, 1e-3, 1e6);
    top.read_u64("watchdog_cycles", c.watchdog_cycles, 1, UINT64_MAX / 2);
    if (const nlohmann::json* j = top.object("word_format")) {
        Reader r(*j, source, "word_format");
        std::string type = "fp32";
        uint32_t integer_bits = 8, fraction_bits = 16;
        r.read("type", type);
        r.read("integer_bits", integer_bits, 0, 24);
        r.read("fraction_bits", fraction_bits, 0, 24);
        r.finish();
        if (type == "fp32") {
            c.word_format = WordFormat::fp32();
        } else if (type == "fp16") {
            c.word_format = WordFormat::fp16();
        } else if (type == "bfloat16") {
            c.word_format = WordFormat::bf16();
        } else if (type == "fixed") {
            if (integer_bits + fraction_bits < 1 || integer_bits + fraction_bits > 24) {
                r.fail("word_format.integer_bits", fmt::format("integer_bits + fraction_bits must be in [1, 24], got {} + {}",
                                                               integer_bits, fraction_bits));
            }
            c.word_format = WordFormat::fixed(static_cast<int>(integer_bits), static_cast<int>(fraction_bits));
        } else {
            r.fail("word_format.type", "unknown format '" + type + "' (known: fp32, fp16, bfloat16, fixed)");
        }
        if (type != "fixed" && (j->contains("integer_bits") || j->contains("fraction_bits"))) {
            r.fail("word_format.integer_bits", "integer_bits and fraction_bits only apply to type \"fixed\"");
        }
    }
    if (const nlohmann::json* j = top.object("memory")) {
        Reader r(*j, source, "memory");
        r.read("banks", c.memory.banks, 1, 1024);
        r.read("latency_cycles", c.memory.latency_cycles, 1, kMaxCount);
        r.read("bytes_per_cycle", c.memory.bytes_per_cycle, 1, kMaxCount);
        r.read("bank_busy_cycles", c.memory.bank_busy_cycles, 1, kMaxCount);
        r.read("bank_interleave_bytes", c.memory.bank_interleave_bytes, 1, kMaxCount);
        r.read("kind", c.memory.kind);
        r.read("record_depth_words", c.memory.record_depth_words);
        r.read("record_min_max", c.memory.record_min_max);
        r.read("record_order", c.memory.record_order);
        if (c.memory.record_order != "raster" && c.memory.record_order != "level") {
            r.fail("memory.record_order", "unknown order '" + c.memory.record_order + "' (known: raster, level)");
        }
        if (c.memory.kind != "flat" && c.memory.kind != "dram") {
            r.fail("memory.kind", "unknown kind '" + c.memory.kind + "' (known: flat, dram)");
        }
        if (const nlohmann::json* d = r.object("dram")) {
            if (c.memory.kind != "dram") r.fail("memory.dram", "only applies to \"kind\": \"dram\"");
            Reader dr(*d, source, "memory.dram");
            std::string preset = c.memory.dram.preset;
            dr.read("preset", preset);
            try {
                c.memory.dram = dram_preset(preset);  // then the keys given override it
            } catch (const std::invalid_argument& error) {
                dr.fail("memory.dram.preset", error.what());
            }
            DramConfig& m = c.memory.dram;
            dr.read("tck_ns", m.tck_ns, 1e-3, 1e3);
            dr.read("channels", m.channels, 1, 1024);
            dr.read("ranks", m.ranks, 1, 64);
            dr.read("banks", m.banks, 1, 1024);
            dr.read("rows", m.rows, 1, uint64_t{1} << 24);
            dr.read("row_bytes", m.row_bytes, 1, kMaxCount);
            dr.read("burst_bytes", m.burst_bytes, 1, kMaxCount);
            dr.read("queue_depth", m.queue_depth, 1, 65536);
            dr.read("address_mapping", m.address_mapping);
            for (auto [key, field] : {std::pair{"t_burst", &m.t_burst}, {"t_cl", &m.t_cl}, {"t_cwl", &m.t_cwl},
                                      {"t_rcd", &m.t_rcd}, {"t_rp", &m.t_rp}, {"t_ras", &m.t_ras}, {"t_wr", &m.t_wr},
                                      {"t_refi", &m.t_refi}, {"t_rfc", &m.t_rfc}}) {
                dr.read(key, *field, 0, kMaxCount);
            }
            if (const nlohmann::json* pj = dr.object("power")) read_dram_power(*pj, source, m);
            dr.finish();
        }
        if (const nlohmann::json* sj = r.object("sram")) {
            Reader sr(*sj, source, "memory.sram");
            SramConfig& m = c.memory.sram;
            sr.read_u64("bytes", m.bytes, 0, uint64_t{1} << 40);
            sr.read("ports", m.ports, 1, 64);
            sr.read("banks", m.banks, 1, 1024);
            sr.read("latency_cycles", m.latency_cycles, 1, kMaxCount);
            sr.read("bytes_per_cycle", m.bytes_per_cycle, 1, kMaxCount);
            sr.read("bank_interleave_bytes", m.bank_interleave_bytes, 1, kMaxCount);
            sr.read("policy", m.policy);
            sr.read("read_pj_per_bit", m.read_pj_per_bit, 0, 1e6);
            sr.read("write_pj_per_bit", m.write_pj_per_bit, 0, 1e6);
            if (m.policy != "coarsest-first" && m.policy != "fill") {
                sr.fail("memory.sram.policy", "unknown policy '" + m.policy + "' (known: coarsest-first, fill)");
            }
            sr.finish();
        }
        if (c.memory.kind == "dram") {
            try {
                check_dram_config(c.memory.dram);
            } catch (const std::invalid_argument& error) {
                r.fail("memory", error.what());
            }
        }
        r.finish();
    }
    if (const nlohmann::json* j = top.object("renderer_port")) {
        Reader r(*j, source, "renderer_port");
        r.read("fragments_per_cycle", c.renderer_port.fragments_per_cycle, 1, 1024);
        r.read("submission_setup_cycles", c.renderer_port.submission_setup_cycles, 0, kMaxCount);
        r.finish();
    }
    if (const nlohmann::json* j = top.object("accumulator")) {
        Reader r(*j, source, "accumulator");
        r.read("max_outstanding", c.accumulator.max_outstanding, 1, 65536);
        r.finish();
    }
    if (const nlohmann::json* j = top.object("geometry")) {
        Reader r(*j, source, "geometry");
        r.read("max_outstanding", c.geometry.max_outstanding, 1, 65536);
        r.read("compute_latency_cycles", c.geometry.compute_latency_cycles, 0, kMaxCount);
        r.finish();
    }
    if (const nlohmann::json* j = top.object("refiner")) {
        Reader r(*j, source, "refiner");
        r.read("max_outstanding_points", c.refiner.max_outstanding_points, 1, 65536);
        r.read("compute_latency_cycles", c.refiner.compute_latency_cycles, 0, kMaxCount);
        r.finish();
    }
    if (const nlohmann::json* j = top.object("failsafe")) {
        Reader r(*j, source, "failsafe");
        r.read("cycles_per_tile", c.failsafe.cycles_per_tile, 0, kMaxCount);
        r.finish();
    }
    if (const nlohmann::json* j = top.object("scan_out")) {
        Reader r(*j, source, "scan_out");
        r.read("enabled", c.scan_out.enabled);
        r.read("pixel_clock_mhz", c.scan_out.pixel_clock_mhz, 1e-3, 1e6);
        r.read("max_outstanding", c.scan_out.max_outstanding, 1, 65536);
        r.finish();
    }
    if (const nlohmann::json* j = top.object("links")) {
        Reader r(*j, source, "links");
        read_link(r, "pass_requests", c.links.pass_requests);
        read_link(r, "fragments", c.links.fragments);
        read_link(r, "primary_fragments", c.links.primary_fragments);
        read_link(r, "memory_requests", c.links.memory_requests);
        read_link(r, "memory_responses", c.links.memory_responses);
        read_link(r, "control", c.links.control);
        r.finish();
    }
    top.finish();
    return c;
}

ControllerConfig load_config(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open the configuration file");
    nlohmann::json json;
    try {
        in >> json;
    } catch (const nlohmann::json::exception& error) {
        throw std::runtime_error(path + ": not valid JSON: " + error.what());
    }
    return config_from_json(json, path);
}

nlohmann::json to_json(const ControllerConfig& c) {
    nlohmann::json word = {{"type", c.word_format.kind == WordKind::bf16 ? "bfloat16" : c.word_format.name()}};
    if (c.word_format.kind == WordKind::fixed) {
        word = {{"type", "fixed"}, {"integer_bits", c.word_format.integer_bits}, {"fraction_bits", c.word_format.fraction_bits}};
    }
    nlohmann::json resolved = {
        {"clock_mhz", c.clock_mhz},
        {"watchdog_cycles", c.watchdog_cycles},
        {"word_format", word},
        {"memory",
         {{"banks", c.memory.banks},
          {"latency_cycles", c.memory.latency_cycles},
          {"bytes_per_cycle", c.memory.bytes_per_cycle},
          {"bank_busy_cycles", c.memory.bank_busy_cycles},
          {"bank_interleave_bytes", c.memory.bank_interleave_bytes}}},
        {"renderer_port",
         {{"fragments_per_cycle", c.renderer_port.fragments_per_cycle},
          {"submission_setup_cycles", c.renderer_port.submission_setup_cycles}}},
        {"accumulator", {{"max_outstanding", c.accumulator.max_outstanding}}},
        {"geometry",
         {{"max_outstanding", c.geometry.max_outstanding},
          {"compute_latency_cycles", c.geometry.compute_latency_cycles}}},
        {"refiner",
         {{"max_outstanding_points", c.refiner.max_outstanding_points},
          {"compute_latency_cycles", c.refiner.compute_latency_cycles}}},
        {"failsafe", {{"cycles_per_tile", c.failsafe.cycles_per_tile}}},
        {"scan_out",
         {{"enabled", c.scan_out.enabled},
          {"pixel_clock_mhz", c.scan_out.pixel_clock_mhz},
          {"max_outstanding", c.scan_out.max_outstanding}}},
        {"links",
         {{"pass_requests", link_json(c.links.pass_requests)},
          {"fragments", link_json(c.links.fragments)},
          {"primary_fragments", link_json(c.links.primary_fragments)},
          {"memory_requests", link_json(c.links.memory_requests)},
          {"memory_responses", link_json(c.links.memory_responses)},
          {"control", link_json(c.links.control)}}},
    };
    // The DRAM's keys when it is the memory (a flat memory's configuration, and so its hash,
    // are what they were before the DRAM model existed).
    if (c.memory.kind == "dram") {
        const DramConfig& m = c.memory.dram;
        resolved["memory"]["kind"] = "dram";
        resolved["memory"]["dram"] = {
            {"preset", m.preset},   {"tck_ns", m.tck_ns},       {"channels", m.channels},
            {"ranks", m.ranks},     {"banks", m.banks},         {"rows", m.rows},
            {"row_bytes", m.row_bytes}, {"burst_bytes", m.burst_bytes}, {"queue_depth", m.queue_depth},
            {"address_mapping", m.address_mapping},
            {"t_burst", m.t_burst}, {"t_cl", m.t_cl},   {"t_cwl", m.t_cwl}, {"t_rcd", m.t_rcd}, {"t_rp", m.t_rp},
            {"t_ras", m.t_ras},     {"t_wr", m.t_wr},   {"t_refi", m.t_refi}, {"t_rfc", m.t_rfc},
            {"power", dram_power_json(m)}};
    }
    if (!c.memory.record_depth_words) resolved["memory"]["record_depth_words"] = false;
    if (!c.memory.record_min_max) resolved["memory"]["record_min_max"] = false;
    if (c.memory.record_order != "raster") resolved["memory"]["record_order"] = c.memory.record_order;
    if (c.memory.sram.bytes > 0) {
        const SramConfig& m = c.memory.sram;
        resolved["memory"]["sram"] = {{"bytes", m.bytes},
                                      {"ports", m.ports},
                                      {"banks", m.banks},
                                      {"latency_cycles", m.latency_cycles},
                                      {"bytes_per_cycle", m.bytes_per_cycle},
                                      {"bank_interleave_bytes", m.bank_interleave_bytes},
                                      {"policy", m.policy},
                                      {"read_pj_per_bit", sram_energy_figures(m).read_pj_per_bit},
                                      {"write_pj_per_bit", sram_energy_figures(m).write_pj_per_bit}};
    }
    return resolved;
}

std::string config_hash(const nlohmann::json& json) {
    const std::string text = json.dump();
    uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char ch : text) {
        h ^= ch;
        h *= 0x100000001b3ull;
    }
    return fmt::format("{:016x}", h);
}

}  // namespace hab::ctl

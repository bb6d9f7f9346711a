#include "hw_model/controller/dram_timing.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

namespace hab::ctl {
namespace {

bool power_of_two(uint64_t v) { return v != 0 && (v & (v - 1)) == 0; }

// memory.dram.power: per supply rail its volts ("vdd") and currents in mA, one array entry per
// rail; each key given replaces that figure of every rail. A "vdd" of another length than the
// preset's replaces the rails, and then every current must be given.
struct DramCurrent {
    const char* key;
    double DramSupply::*field;
    const char* meaning;
};
const DramCurrent kDramCurrents[] = {
    {"idd0", &DramSupply::idd0, "IDD0 (one bank activating and precharging)"},
    {"idd2n", &DramSupply::idd2n, "IDD2N (precharge standby)"},
    {"idd3n", &DramSupply::idd3n, "IDD3N (active standby)"},
    {"idd4r", &DramSupply::idd4r, "IDD4R (burst read)"},
    {"idd4w", &DramSupply::idd4w, "IDD4W (burst write)"},
    {"idd5", &DramSupply::idd5, "IDD5 (all-bank refresh burst)"}};

void read_dram_power(ConfigReader& parent, DramConfig& m) {
    const nlohmann::json* json = parent.object("power");
    if (json == nullptr) return;
    ConfigReader r(*json, parent.source(), parent.key_path("power"));
    std::vector<double> values;
    bool new_rails = false;
    if (r.read_numbers("vdd", values, 1e-3, 100)) {
        new_rails = values.size() != m.supplies.size();
        if (new_rails) m.supplies.assign(values.size(), DramSupply{});
        for (size_t i = 0; i < values.size(); ++i) m.supplies[i].volts = values[i];
    }
    for (const auto& [key, field, meaning] : kDramCurrents) {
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
    for (const auto& [key, field, meaning] : kDramCurrents) {
        for (const DramSupply& s : m.supplies) out[key].push_back(s.*field);
    }
    return out;
}

std::string rails_text(const DramConfig& m, double DramSupply::*field) {
    std::string out;
    for (const DramSupply& s : m.supplies) out += (out.empty() ? "" : ", ") + fmt::format("{}", s.*field);
    return out;
}

}  // namespace

void declare_parameters(Parameters<DramConfig>& p) {
    p.custom({"preset",
              [](ConfigReader& r, DramConfig& c) {
                  std::string preset = c.preset;
                  r.read("preset", preset);
                  try {
                      c = dram_preset(preset);  // then the keys given override it
                  } catch (const std::invalid_argument& error) {
                      r.fail(r.key_path("preset"), error.what());
                  }
              },
              [](const DramConfig& c, nlohmann::json& out) { out["preset"] = c.preset; },
              [](const std::string& prefix, const DramConfig& defaults, std::vector<ParameterRow>& rows) {
                  rows.push_back({prefix + "preset", defaults.preset, "lpddr4-3200, hbm2",
                                  "the part whose figures the other keys default to (see [DRAM](#dram))"});
              }});
    p.number("tck_ns", &DramConfig::tck_ns, 1e-3, 1e3, "the DRAM clock period the `t_*` keys count");
    p.whole("channels", &DramConfig::channels, 1, 1024, "channels, each its own data bus (a power of two)");
    p.whole("ranks", &DramConfig::ranks, 1, 64, "ranks per channel (a power of two)");
    p.whole("banks", &DramConfig::banks, 1, 1024, "banks per rank (a power of two)");
    p.whole("rows", &DramConfig::rows, 1, uint64_t{1} << 24, "rows per bank (a power of two)");
    p.whole("row_bytes", &DramConfig::row_bytes, 1, kMaxCount, "a row (page) of one bank in one channel");
    p.whole("burst_bytes", &DramConfig::burst_bytes, 1, kMaxCount, "one burst on one channel's data bus");
    p.whole("queue_depth", &DramConfig::queue_depth, 1, 65536, "requests in flight at most (the transaction queue)");
    p.text("address_mapping", &DramConfig::address_mapping, "ro, ra, ba, co, ch in any order",
           "the address fields from the most to the least significant");
    p.whole("t_burst", &DramConfig::t_burst, 0, kMaxCount, "tBURST, DRAM clocks");
    p.whole("t_cl", &DramConfig::t_cl, 0, kMaxCount, "tCL (read CAS to data)");
    p.whole("t_cwl", &DramConfig::t_cwl, 0, kMaxCount, "tCWL (write CAS to data)");
    p.whole("t_rcd", &DramConfig::t_rcd, 0, kMaxCount, "tRCD (ACT to CAS)");
    p.whole("t_rp", &DramConfig::t_rp, 0, kMaxCount, "tRP (PRE to ACT)");
    p.whole("t_ras", &DramConfig::t_ras, 0, kMaxCount, "tRAS (ACT to PRE)");
    p.whole("t_wr", &DramConfig::t_wr, 0, kMaxCount, "tWR (write data to PRE)");
    p.whole("t_refi", &DramConfig::t_refi, 0, kMaxCount, "tREFI (refresh interval)");
    p.whole("t_rfc", &DramConfig::t_rfc, 0, kMaxCount, "tRFC (all-bank refresh)");
    p.custom({"power", read_dram_power,
              [](const DramConfig& c, nlohmann::json& out) { out["power"] = dram_power_json(c); },
              [](const std::string& prefix, const DramConfig& defaults, std::vector<ParameterRow>& rows) {
                  rows.push_back({prefix + "power.vdd", rails_text(defaults, &DramSupply::volts),
                                  "[0.001, 100], one entry per rail", "supply volts (see [Energy](#energy))"});
                  for (const auto& [key, field, meaning] : kDramCurrents) {
                      rows.push_back({prefix + "power." + key, rails_text(defaults, field), "[0, 1e+06], one per rail",
                                      std::string(meaning) + ", mA per channel and rank"});
                  }
              }});
}

DramConfig dram_preset(const std::string& name) {
    DramConfig c;  // the defaults are the LPDDR4-3200 preset
    if (name == "lpddr4-3200") return c;
    if (name == "hbm2") {
        c.preset = "hbm2";
        c.tck_ns = 1.0;
        c.channels = 8;
        c.ranks = 1;
        c.banks = 16;
        c.rows = 32768;
        c.row_bytes = 1024;
        c.burst_bytes = 64;
        c.t_burst = 2;
        c.t_cl = 14;
        c.t_cwl = 4;
        c.t_rcd = 14;
        c.t_rp = 14;
        c.t_ras = 34;
        c.t_wr = 16;
        c.t_refi = 3900;
        c.t_rfc = 260;
        c.supplies = {{1.2, 65.0, 40.0, 55.0, 390.0, 500.0, 250.0}};  // DRAMsim3's HBM2_8Gb_x128 [power]
        return c;
    }
    throw std::invalid_argument("unknown DRAM preset '" + name + "' (known: lpddr4-3200, hbm2)");
}

void check_dram_config(const DramConfig& c) {
    const auto need = [](bool ok, const char* key, const std::string& problem) {
        if (!ok) throw std::invalid_argument(std::string("memory.dram.") + key + ": " + problem);
    };
    need(c.tck_ns > 0 && std::isfinite(c.tck_ns), "tck_ns", "must be a positive number of nanoseconds");
    need(power_of_two(c.channels), "channels", "must be a power of two");
    need(power_of_two(c.ranks), "ranks", "must be a power of two");
    need(power_of_two(c.banks), "banks", "must be a power of two");
    need(power_of_two(c.rows), "rows", "must be a power of two");
    need(power_of_two(c.burst_bytes), "burst_bytes", "must be a power of two");
    need(power_of_two(c.row_bytes) && c.row_bytes >= c.burst_bytes, "row_bytes",
         "must be a power of two of at least burst_bytes");
    need(c.queue_depth >= 1, "queue_depth", "must be at least 1");
    need(c.t_burst >= 1 && c.t_cl >= 1 && c.t_rcd >= 1 && c.t_rp >= 1, "t_burst, t_cl, t_rcd, t_rp", "must be at least 1");
    need(c.t_refi > c.t_rfc, "t_refi", "must be longer than t_rfc");
    need(!c.supplies.empty(), "power.vdd", "must name at least one supply");
    for (const DramSupply& s : c.supplies) {
        need(s.volts > 0, "power.vdd", "every supply must be above 0 volts");
        need(s.idd0 >= s.idd3n && s.idd4r >= s.idd3n && s.idd4w >= s.idd3n && s.idd5 >= s.idd3n && s.idd3n >= s.idd2n, "power",
             "the currents must satisfy idd0, idd4r, idd4w, idd5 >= idd3n >= idd2n on every supply");
    }
    // The mapping: the five fields, each once.
    std::string fields[5];
    size_t n = 0, begin = 0;
    while (begin <= c.address_mapping.size() && n < 6) {
        const size_t end = std::min(c.address_mapping.find('-', begin), c.address_mapping.size());
        if (n < 5) fields[n] = c.address_mapping.substr(begin, end - begin);
        ++n;
        begin = end + 1;
    }
    bool ok = n == 5;
    for (const char* f : {"ch", "ra", "ba", "ro", "co"}) ok = ok && std::count(fields, fields + 5, f) == 1;
    need(ok, "address_mapping", "'" + c.address_mapping +
                                    "' must name ch, ra, ba, ro and co once each, most significant first, e.g. ro-ra-ba-co-ch");
}

const char* to_string(DramTiming::Row row) {
    switch (row) {
        case DramTiming::Row::hit: return "hit";
        case DramTiming::Row::miss: return "miss";
        case DramTiming::Row::conflict: return "conflict";
    }
    return "?";
}

DramTiming::DramTiming(const DramConfig& config, double controller_clock_mhz) : config_(config) {
    check_dram_config(config_);
    // n DRAM clocks of tck_ns, in whole controller cycles of 1000 / clock_mhz ns, rounded up.
    const double ratio = config_.tck_ns * controller_clock_mhz / 1000.0;
    const auto in_cycles = [&](uint32_t n) {
        return n == 0 ? uint64_t{0} : std::max<uint64_t>(1, static_cast<uint64_t>(std::ceil(n * ratio - 1e-9)));
    };
    cycles_ = Cycles{in_cycles(config_.t_burst), in_cycles(config_.t_cl),  in_cycles(config_.t_cwl),
                     in_cycles(config_.t_rcd),   in_cycles(config_.t_rp),  in_cycles(config_.t_ras),
                     in_cycles(config_.t_wr),    in_cycles(config_.t_refi), in_cycles(config_.t_rfc)};
    std::vector<Field> msb_first;
    size_t begin = 0;
    while (begin <= config_.address_mapping.size()) {
        const size_t end = std::min(config_.address_mapping.find('-', begin), config_.address_mapping.size());
        const std::string f = config_.address_mapping.substr(begin, end - begin);
        msb_first.push_back(f == "ch"   ? Field::channel
                            : f == "ra" ? Field::rank
                            : f == "ba" ? Field::bank
                            : f == "ro" ? Field::row
                                        : Field::column);
        begin = end + 1;
    }
    mapping_.assign(msb_first.rbegin(), msb_first.rend());
    banks_.resize(static_cast<size_t>(config_.channels) * config_.ranks * config_.banks);
    ranks_.resize(static_cast<size_t>(config_.channels) * config_.ranks, Rank{cycles_.refi, 0});
    bus_slots_.resize(config_.channels);
}

DramTiming::Location DramTiming::locate(uint64_t address) const {
    uint64_t x = address / config_.burst_bytes;
    Location l;
    for (Field f : mapping_) {
        switch (f) {
            case Field::channel: l.channel = static_cast<uint32_t>(x % config_.channels); x /= config_.channels; break;
            case Field::rank: l.rank = static_cast<uint32_t>(x % config_.ranks); x /= config_.ranks; break;
            case Field::bank: l.bank = static_cast<uint32_t>(x % config_.banks); x /= config_.banks; break;
            case Field::column: {
                const uint64_t columns = config_.row_bytes / config_.burst_bytes;
                l.column = static_cast<uint32_t>(x % columns);
                x /= columns;
                break;
            }
            case Field::row: l.row = x % config_.rows; x /= config_.rows; break;
        }
    }
    return l;
}

void DramTiming::refresh_until(Rank& r, uint32_t rank_index, uint32_t channel_index, uint64_t cycle) {
    while (r.next_refresh <= cycle) {
        // All banks precharged first (each when it may), then tRFC with every row closed.
        uint64_t start = std::max(r.next_refresh, r.busy_until);
        for (uint32_t b = 0; b < config_.banks; ++b) {
            Bank& bank = bank_of(Location{channel_index, rank_index, b, 0, 0});
            if (bank.open) start = std::max(start, bank.pre_ready + cycles_.rp);
        }
        r.busy_until = start + cycles_.rfc;
        for (uint32_t b = 0; b < config_.banks; ++b) {
            Bank& bank = bank_of(Location{channel_index, rank_index, b, 0, 0});
            bank.open = false;
            bank.act_ready = std::max(bank.act_ready, r.busy_until);
        }
        r.next_refresh += cycles_.refi;
        ++refreshes_;
    }
}

uint64_t DramTiming::reserve_bus(uint32_t channel_index, uint64_t now, uint64_t earliest, uint64_t length) {
    std::map<uint64_t, uint64_t>& slots = bus_slots_[channel_index];
    while (!slots.empty() && slots.begin()->second <= now) slots.erase(slots.begin());  // past bursts
    uint64_t start = earliest;
    for (const auto& [begin, end] : slots) {
        if (end <= start) continue;
        if (begin >= start + length) break;  // the gap before this one fits
        start = end;
    }
    slots.emplace(start, start + length);
    return start;
}

DramTiming::Access DramTiming::access(uint64_t cycle, uint64_t address, uint32_t bytes, bool write) {
    const Location l = locate(address);
    Rank& rank = ranks_[static_cast<size_t>(l.channel) * config_.ranks + l.rank];
    refresh_until(rank, l.rank, l.channel, cycle);
    Access a;
    const uint64_t start = std::max(cycle, rank.busy_until);
    a.refresh_wait = start > cycle;
    Bank& bank = bank_of(l);
    uint64_t cas = 0;
    if (bank.open && bank.row == l.row) {
        a.row = Row::hit;
        cas = std::max(start, bank.cas_ready);
    } else {
        uint64_t act = std::max(start, bank.act_ready);
        a.row = Row::miss;
        if (bank.open) {
            a.row = Row::conflict;
            const uint64_t pre = std::max(start, bank.pre_ready);
            act = std::max(act, pre + cycles_.rp);
        }
        bank.open = true;
        bank.row = l.row;
        bank.pre_ready = act + cycles_.ras;
        cas = act + cycles_.rcd;
    }
    const uint64_t offset = address % config_.burst_bytes;
    a.bursts = static_cast<uint32_t>((offset + std::max<uint32_t>(bytes, 1) + config_.burst_bytes - 1) / config_.burst_bytes);
    const uint64_t latency = write ? cycles_.cwl : cycles_.cl;
    const uint64_t busy = uint64_t{a.bursts} * cycles_.burst;
    a.data_start = reserve_bus(l.channel, cycle, cas + latency, busy);
    a.done = a.data_start + busy;
    data_bus_cycles_ += busy;
    // The next CAS to this bank may follow the last burst's CAS; a write holds PRE for tWR.
    bank.cas_ready = a.data_start - latency + busy;
    if (write) bank.pre_ready = std::max(bank.pre_ready, a.done + cycles_.wr);
    return a;
}

}  // namespace hab::ctl

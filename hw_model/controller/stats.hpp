#pragma once
// Statistics registered by name: a registry owned by each Simulator (no globals).
#include <cstdint>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace hab::ctl {

class StatsRegistry {
public:
    // Registers a new counter (starting at 0) and returns a reference that stays valid for
    // the registry's lifetime. Throws std::logic_error when the name is already registered.
    uint64_t& add_counter(const std::string& name);
    // The counter's value; throws std::out_of_range naming an unknown counter.
    uint64_t get(const std::string& name) const;
    bool contains(const std::string& name) const { return counters_.count(name) != 0; }
    const std::map<std::string, uint64_t>& counters() const { return counters_; }

    // {"name": value, ...} sorted by name.
    nlohmann::json to_json() const;

private:
    std::map<std::string, uint64_t> counters_;
};

}  // namespace hab::ctl

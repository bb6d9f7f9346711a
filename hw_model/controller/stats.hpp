#pragma once
// Statistics registered by name: a registry owned by each Simulator (no globals). Counters
// (whole numbers the units bump) and figures (numbers derived from counters once a run ends:
// energies, rates), in one namespace of names.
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
    bool contains(const std::string& name) const { return counters_.count(name) != 0 || figures_.count(name) != 0; }
    const std::map<std::string, uint64_t>& counters() const { return counters_; }

    // Registers a derived figure; throws std::logic_error when the name is already registered
    // (as a counter or a figure).
    void add_figure(const std::string& name, double value);
    // The figure's value; throws std::out_of_range naming an unknown figure.
    double figure(const std::string& name) const;
    const std::map<std::string, double>& figures() const { return figures_; }

    // {"name": value, ...} sorted by name, counters and figures together.
    nlohmann::json to_json() const;

private:
    std::map<std::string, uint64_t> counters_;
    std::map<std::string, double> figures_;
};

}  // namespace hab::ctl

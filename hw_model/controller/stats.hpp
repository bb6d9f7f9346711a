#pragma once
// Statistics registered by name: a registry owned by each Simulator (no globals). Counters
// (whole numbers the units bump) and figures (numbers derived from counters once a run ends:
// energies, rates), in one namespace of names. A unit registers its counters through a
// StatsScope, the scope its instance is given where it is wired ("<scope>.<name>"), so two
// instances of a unit never collide; the frame's totals that several units may add to (the
// points decided per flag, the phases, a level's cycles) are frame counters, one per name.
#include <cstdint>
#include <map>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace hab::ctl {

class StatsRegistry {
public:
    // Registers a new counter (starting at 0) and returns a reference that stays valid for
    // the registry's lifetime. Throws std::logic_error when the name is already registered.
    uint64_t& add_counter(const std::string& name);
    // A counter of the frame that every unit asking for `name` shares (registered on the first
    // call); throws std::logic_error when `name` is registered as a unit's counter or a figure.
    uint64_t& frame_counter(const std::string& name);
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
    std::set<std::string> frame_counters_;
};

// A unit instance's part of the registry: counter("reads") registers "<scope>.reads".
class StatsScope {
public:
    StatsScope(StatsRegistry& registry, std::string scope) : registry_(&registry), scope_(std::move(scope)) {}
    uint64_t& counter(const std::string& name) const { return registry_->add_counter(scope_ + "." + name); }
    uint64_t& frame_counter(const std::string& name) const { return registry_->frame_counter(name); }
    const std::string& scope() const { return scope_; }

private:
    StatsRegistry* registry_;
    std::string scope_;
};

}  // namespace hab::ctl

// The simulation kernel: links, units, the statistics registry and the simulator.
#include <sstream>
#include <stdexcept>

#include "hw_model/controller/link.hpp"
#include "hw_model/controller/simulator.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

const char* to_string(UnitState state) {
    switch (state) {
        case UnitState::idle: return "idle";
        case UnitState::busy: return "busy";
        case UnitState::stalled: return "stalled";
    }
    return "?";
}

// --- LinkBase ------------------------------------------------------------------------------

LinkBase::LinkBase(std::string name, const LinkParams& params) : name_(std::move(name)), params_(params) {
    if (params_.latency_cycles < 1) fail("latency_cycles must be >= 1");
    if (params_.items_per_cycle < 1) fail("items_per_cycle must be >= 1");
    if (params_.capacity < 1) fail("capacity must be >= 1");
}

void LinkBase::fail(const std::string& what) const { throw std::logic_error("link '" + name_ + "': " + what); }

void LinkBase::bind_producer(const Unit& unit) {
    if (producer_ != nullptr) {
        fail("a second producer '" + unit.name() + "' (already produced by '" + producer_->name() + "')");
    }
    producer_ = &unit;
}

void LinkBase::bind_consumer(const Unit& unit, bool* asleep) {
    if (consumer_ != nullptr) {
        fail("a second consumer '" + unit.name() + "' (already consumed by '" + consumer_->name() + "')");
    }
    consumer_ = &unit;
    consumer_asleep_ = asleep;
}

// --- StatsRegistry -------------------------------------------------------------------------

uint64_t& StatsRegistry::add_counter(const std::string& name) {
    auto [it, inserted] = counters_.emplace(name, 0);
    if (!inserted) throw std::logic_error("statistic '" + name + "' is registered twice");
    return it->second;
}

uint64_t StatsRegistry::get(const std::string& name) const {
    const auto it = counters_.find(name);
    if (it == counters_.end()) throw std::out_of_range("no statistic named '" + name + "'");
    return it->second;
}

nlohmann::json StatsRegistry::to_json() const {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [name, value] : counters_) out[name] = value;
    return out;
}

// --- Simulator -----------------------------------------------------------------------------

Simulator::Simulator(uint64_t watchdog_cycles) : watchdog_cycles_(watchdog_cycles) {
    if (watchdog_cycles_ < 1) throw std::invalid_argument("watchdog_cycles must be >= 1");
}

void Simulator::check_new_link(const std::string& name, const LinkParams&) const {
    if (started_) throw std::logic_error("link '" + name + "' added after the simulation started");
    for (const auto& link : links_) {
        if (link->name() == name) throw std::logic_error("two links named '" + name + "'");
    }
}

void Simulator::add_unit_ptr(std::unique_ptr<Unit> unit) {
    if (started_) throw std::logic_error("unit '" + unit->name() + "' added after the simulation started");
    for (const auto& u : units_) {
        if (u->name() == unit->name()) throw std::logic_error("two units named '" + unit->name() + "'");
    }
    units_.push_back(std::move(unit));
}

void Simulator::start() {
    if (started_) return;
    for (const auto& link : links_) {
        if (link->producer() == nullptr && link->consumer() == nullptr) {
            throw std::logic_error("link '" + link->name() + "' has neither a producer nor a consumer");
        }
        if (link->producer() == nullptr) {
            throw std::logic_error("link '" + link->name() + "' has no producer (consumer '" + link->consumer()->name() + "')");
        }
        if (link->consumer() == nullptr) {
            throw std::logic_error("link '" + link->name() + "' has no consumer (producer '" + link->producer()->name() + "')");
        }
    }
    for (const auto& unit : units_) {
        unit_counters_.push_back(UnitCounters{&stats_.add_counter("unit." + unit->name() + ".busy_cycles"),
                                              &stats_.add_counter("unit." + unit->name() + ".stall_cycles"),
                                              &stats_.add_counter("unit." + unit->name() + ".idle_cycles")});
    }
    cycles_counter_ = &stats_.add_counter("cycles.total");
    for (const auto& link : links_) link->set_clock(&clock_);
    const auto free = [](const Unit* unit) { return unit != nullptr && unit->free_running(); };
    for (const auto& link : links_) {
        link->set_activity_counter(free(link->producer()) || free(link->consumer()) ? &free_activity_ : &activity_);
    }
    for (const auto& unit : units_) unit->set_progress_counter(free(unit.get()) ? &free_activity_ : &activity_);
    started_ = true;
}

bool Simulator::others_done() const {
    for (const auto& unit : units_) {
        if (!unit->free_running() && !unit->done()) return false;
    }
    return true;
}

void Simulator::step() {
    if (!started_) start();
    const uint64_t c = cycle_;
    clock_ = c;  // every link reads it: links advance first
    for (size_t i = units_.size(); i-- > 0;) {
        Unit& unit = *units_[i];
        if (unit.asleep_) {  // done, idle, nothing pushed to it since: ticking would do nothing
            ++*unit_counters_[i].idle;
            continue;
        }
        unit.tick(c);
        switch (unit.state()) {
            case UnitState::busy: ++*unit_counters_[i].busy; break;
            case UnitState::stalled: ++*unit_counters_[i].stalled; break;
            case UnitState::idle: {
                ++*unit_counters_[i].idle;
                bool inputs_empty = true;
                for (const LinkBase* link : unit.inputs_) inputs_empty = inputs_empty && link->occupancy() == 0;
                if (inputs_empty && unit.done()) unit.asleep_ = true;
                break;
            }
        }
    }
    ++cycle_;
    ++*cycles_counter_;
    if (on_cycle_end) on_cycle_end(c);
}

std::string Simulator::report() const {
    std::ostringstream out;
    for (const auto& unit : units_) {
        out << "  " << unit->name() << " (" << to_string(unit->state()) << "): " << unit->waiting_on() << "\n";
    }
    for (const auto& link : links_) {
        if (link->occupancy() > 0) out << "  link " << link->name() << ": " << link->occupancy() << " item(s) in flight\n";
    }
    return out.str();
}

uint64_t Simulator::run(const std::function<bool()>& finished, uint64_t max_cycles) {
    start();
    last_activity_ = activity_;
    last_free_activity_ = free_activity_;
    last_activity_cycle_ = cycle_;
    while (!finished()) {
        if (cycle_ >= max_cycles) {
            throw std::runtime_error("simulation did not finish within " + std::to_string(max_cycles) + " cycles:\n" +
                                     report());
        }
        step();
        // Movement: any push, pop or progress of a watched unit; a free-running unit's only
        // counts once every other unit is done.
        bool moved = activity_ != last_activity_;
        if (!moved && free_activity_ != last_free_activity_) moved = others_done();
        last_activity_ = activity_;
        last_free_activity_ = free_activity_;
        if (moved) {
            last_activity_cycle_ = cycle_;
        } else if (cycle_ - last_activity_cycle_ >= watchdog_cycles_) {
            throw std::runtime_error("watchdog: nothing moved for " + std::to_string(watchdog_cycles_) +
                                     " cycles (at cycle " + std::to_string(cycle_) + "); units wait on:\n" + report());
        }
    }
    return cycle_;
}

}  // namespace hab::ctl

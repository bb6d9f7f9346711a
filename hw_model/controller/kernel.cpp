// The simulation kernel: links, units, the statistics registry and the simulator.
#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "hw_model/controller/link.hpp"
#include "hw_model/controller/simulator.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

void declare_parameters(Parameters<LinkParams>& p) {
    p.whole("latency_cycles", &LinkParams::latency_cycles, 1, kMaxCount, "push to visible");
    p.whole("items_per_cycle", &LinkParams::items_per_cycle, 1, 1024, "pushes per cycle");
    p.whole("capacity", &LinkParams::capacity, 1, kMaxCount, "items in flight plus items waiting");
}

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

void LinkBase::fail_full() const {
    fail("push into a full link (capacity " + std::to_string(params_.capacity) + "): the producer must check can_push()");
}

void LinkBase::fail_bandwidth() const {
    fail("push beyond the bandwidth of " + std::to_string(params_.items_per_cycle) + " items per cycle");
}

void LinkBase::fail_empty(const char* operation) const { fail(std::string(operation) + " with no visible item"); }

void LinkBase::bind_producer(const Unit& unit, uint64_t* wake) {
    if (producer_ != nullptr) {
        fail("a second producer '" + unit.name() + "' (already produced by '" + producer_->name() + "')");
    }
    producer_ = &unit;
    producer_wake_ = wake;
}

void LinkBase::bind_consumer(const Unit& unit, bool* asleep, uint64_t* wake) {
    if (consumer_ != nullptr) {
        fail("a second consumer '" + unit.name() + "' (already consumed by '" + consumer_->name() + "')");
    }
    consumer_ = &unit;
    consumer_asleep_ = asleep != nullptr ? asleep : &no_sleeper_;
    consumer_wake_ = wake;
}

// --- StatsRegistry -------------------------------------------------------------------------

uint64_t& StatsRegistry::add_counter(const std::string& name) {
    if (figures_.count(name) != 0 || frame_counters_.count(name) != 0) {
        throw std::logic_error("statistic '" + name + "' is registered twice");
    }
    auto [it, inserted] = counters_.emplace(name, 0);
    if (!inserted) throw std::logic_error("statistic '" + name + "' is registered twice");
    return it->second;
}

uint64_t& StatsRegistry::frame_counter(const std::string& name) {
    if (frame_counters_.count(name) != 0) return counters_.at(name);
    uint64_t& counter = add_counter(name);
    frame_counters_.insert(name);
    return counter;
}

uint64_t StatsRegistry::get(const std::string& name) const {
    const auto it = counters_.find(name);
    if (it == counters_.end()) throw std::out_of_range("no statistic named '" + name + "'");
    return it->second;
}

void StatsRegistry::add_figure(const std::string& name, double value) {
    if (counters_.count(name) != 0 || !figures_.emplace(name, value).second) {
        throw std::logic_error("statistic '" + name + "' is registered twice");
    }
}

double StatsRegistry::figure(const std::string& name) const {
    const auto it = figures_.find(name);
    if (it == figures_.end()) throw std::out_of_range("no figure named '" + name + "'");
    return it->second;
}

nlohmann::json StatsRegistry::to_json() const {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [name, value] : counters_) out[name] = value;
    for (const auto& [name, value] : figures_) out[name] = value;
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
    static_assert(static_cast<int>(UnitState::idle) == 0 && static_cast<int>(UnitState::busy) == 1 &&
                  static_cast<int>(UnitState::stalled) == 2);
    for (const auto& unit : units_) {
        UnitCounters counters{&stats_.add_counter("unit." + unit->name() + ".busy_cycles"),
                              &stats_.add_counter("unit." + unit->name() + ".stall_cycles"),
                              &stats_.add_counter("unit." + unit->name() + ".idle_cycles")};
        unit_counters_.push_back(counters);
        unit->state_counters_[static_cast<int>(UnitState::idle)] = counters.idle;
        unit->state_counters_[static_cast<int>(UnitState::busy)] = counters.busy;
        unit->state_counters_[static_cast<int>(UnitState::stalled)] = counters.stalled;
        unit->free_running_ = unit->free_running();
        ticked_.push_back(unit.get());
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
    for (const Unit* unit : ticked_) {
        if (!unit->free_running_ && !unit->done()) return false;
    }
    return true;
}

void Simulator::wake(Unit& unit, uint64_t c) {
    const uint64_t n = c - unit.sleep_from_;
    const uint64_t before = activity_;
    unit.skip(n);
    *unit.state_counters_[static_cast<int>(unit.quiet_.state)] += n;
    // Progress of the quiet cycles was movement in those cycles (progressing_sleepers_), not now.
    last_activity_ += activity_ - before;
    if (unit.quiet_.progress) --progressing_sleepers_;
    unit.sleeping_ = false;
    unit.wake_ = 0;
}

void Simulator::rouse(Unit& unit) {
    if (unit.sleeping_) wake(unit, cycle_);
    unit.asleep_ = false;
    unit.wake_ = 0;
    all_quiet_ = false;
}

void Simulator::step() {
    if (!started_) start();
    step_cycle();
}

[[gnu::always_inline]] inline void Simulator::step_cycle() {
    const uint64_t c = cycle_;
    clock_ = c;  // every link reads it: links advance first
    bool all_quiet = true;
    Unit* const* const units = ticked_.data();
    for (size_t i = ticked_.size(); i-- > 0;) {
        Unit& unit = *units[i];
        if (unit.asleep_) {  // done, idle, nothing pushed to it since: ticking would do nothing
            ++*unit.state_counters_[static_cast<int>(UnitState::idle)];
            continue;
        }
        if (unit.wake_ > c) continue;  // quiet (fast-forward): its cycles are counted when it wakes
        if (unit.sleeping_) wake(unit, c);
        unit.tick(c);
        const UnitState state = unit.state_;
        ++*unit.state_counters_[static_cast<int>(state)];
        if (state == UnitState::idle) {
            bool inputs_empty = true;
            for (const LinkBase* link : unit.inputs_) inputs_empty = inputs_empty && link->occupancy() == 0;
            if (inputs_empty && unit.done()) {
                unit.stay_awake_ = false;
                unit.asleep_ = true;
                continue;
            }
        }
        if (unit.stay_awake_) {  // its next tick is not quiet (the unit's own hint): no need to ask
            unit.stay_awake_ = false;
            all_quiet = false;
            continue;
        }
        if (sleep_enabled_) {
            clock_ = c + 1;  // as the unit's next tick will see its links
            Unit::Quiet q = unit.quiet(c + 1);
            clock_ = c;
            // An item already pushed to it wakes it when it becomes visible (units only look at
            // the head of a link; the items behind it become visible no earlier).
            for (size_t k = 0; q.until > c + 1 && k < unit.inputs_.size(); ++k) {
                const uint64_t ready = unit.inputs_[k]->head_ready_cycle();
                if (ready > c + 1 && ready < q.until) q.until = ready;
            }
            if (q.until > c + 1) {
                unit.quiet_ = q;
                unit.sleeping_ = true;
                unit.sleep_from_ = c + 1;
                unit.wake_ = q.until;
                unit.set_state(q.state);
                if (q.progress) ++progressing_sleepers_;
                continue;
            }
        }
        all_quiet = false;
    }
    all_quiet_ = all_quiet;
    ++cycle_;
    ++*cycles_counter_;
    if (on_cycle_end) on_cycle_end(c);
}

void Simulator::wake_all() {
    for (Unit* unit : ticked_) {
        if (unit->sleeping_) wake(*unit, cycle_);
    }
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
    sleep_enabled_ = fast_forward_ && !on_cycle_end;
    try {
        while (!finished()) {
            if (cycle_ >= max_cycles) {
                throw std::runtime_error("simulation did not finish within " + std::to_string(max_cycles) + " cycles:\n" +
                                         report());
            }
            // Every unit quiet or asleep: jump to the first wake-up, never beyond the cycle the
            // watchdog would fire at or max_cycles, so both fire exactly when ticking would.
            uint64_t next = 0;  // some unit stayed awake in the last cycle: tick the next one
            if (all_quiet_) {
                next = UINT64_MAX;
                for (const auto& unit : units_) {
                    if (!unit->asleep_) next = std::min(next, unit->wake_);
                }
            }
            if (next > cycle_) {
                uint64_t target = std::min(next, max_cycles);
                if (progressing_sleepers_ == 0 && watchdog_cycles_ <= UINT64_MAX - last_activity_cycle_) {
                    target = std::min(target, last_activity_cycle_ + watchdog_cycles_);
                }
                if (target > cycle_) {
                    const uint64_t n = target - cycle_;
                    for (size_t i = 0; i < units_.size(); ++i) {
                        if (units_[i]->asleep_) *unit_counters_[i].idle += n;
                    }
                    cycle_ = target;
                    *cycles_counter_ += n;
                    skipped_cycles_ += n;
                }
            } else {
                step_cycle();
            }
            // Movement: any push, pop or progress of a watched unit (a quiet unit that notes
            // progress every cycle moves every cycle); a free-running unit's only counts once
            // every other unit is done.
            bool moved = activity_ != last_activity_ || progressing_sleepers_ > 0;
            if (!moved && free_activity_ != last_free_activity_) moved = others_done();
            last_activity_ = activity_;
            last_free_activity_ = free_activity_;
            if (moved) {
                last_activity_cycle_ = cycle_;
            } else if (cycle_ - last_activity_cycle_ >= watchdog_cycles_) {
                wake_all();
                throw std::runtime_error("watchdog: nothing moved for " + std::to_string(watchdog_cycles_) +
                                         " cycles (at cycle " + std::to_string(cycle_) + "); units wait on:\n" + report());
            }
        }
    } catch (...) {
        wake_all();
        sleep_enabled_ = false;
        throw;
    }
    wake_all();  // the quiet cycles of units still asleep are counted
    sleep_enabled_ = false;
    return cycle_;
}

}  // namespace hab::ctl

#pragma once
// The simulation kernel: owns the units and the links, checks the wiring at start, ticks
// in one fixed order, and runs a watchdog.
//
// Tick-order rule (docs/controller.md): at the start of cycle c every link advances (its
// clock becomes c, its per-cycle bandwidth budget is reset); then the units tick in the
// REVERSE of the order they were added. Units are added in pipeline order (producers before
// consumers), so consumers tick before their producers: a slot a consumer frees in cycle c
// can be refilled by its producer in the same cycle c. Latency does not depend on the order:
// an item pushed in cycle c is visible from c + latency_cycles (>= 1) on, whoever ticks first.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/controller/link.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

class Simulator {
public:
    // watchdog_cycles: cycles without any link activity or unit progress after which run()
    // throws, listing what each unit waits on.
    explicit Simulator(uint64_t watchdog_cycles = 100000);

    template <class T>
    Link<T>& add_link(const std::string& name, const LinkParams& params) {
        check_new_link(name, params);
        auto link = std::make_unique<Link<T>>(name, params);
        Link<T>& ref = *link;
        links_.push_back(std::move(link));
        return ref;
    }

    template <class U, class... Args>
    U& add_unit(Args&&... args) {
        auto unit = std::make_unique<U>(std::forward<Args>(args)...);
        U& ref = *unit;
        add_unit_ptr(std::move(unit));
        return ref;
    }

    StatsRegistry& stats() { return stats_; }
    const StatsRegistry& stats() const { return stats_; }

    // Checks that every link has exactly one producer and one consumer (std::logic_error
    // naming the link otherwise) and registers the per-unit counters. Called by run() too.
    void start();
    // Advances one cycle.
    void step();
    // Steps until finished() holds after a cycle; returns the cycles simulated. Throws
    // std::runtime_error from the watchdog, or when max_cycles pass.
    uint64_t run(const std::function<bool()>& finished, uint64_t max_cycles = UINT64_MAX);

    uint64_t cycle() const { return cycle_; }  // cycles completed so far
    // Ticks `unit` again from the next cycle on: for work given to it outside its links (the
    // record cache's end-of-frame flush) while it was asleep or quiet.
    void rouse(Unit& unit);
    const std::vector<std::unique_ptr<Unit>>& units() const { return units_; }
    const std::vector<std::unique_ptr<LinkBase>>& links() const { return links_; }
    // The watchdog's report: every unit's state and what it waits on, every non-empty link.
    std::string report() const;

    // Called after every cycle (for traces); may be empty. While it is set, run() ticks every
    // cycle (no fast-forward).
    std::function<void(uint64_t cycle)> on_cycle_end;

    // Fast-forward in run() (on by default): a unit whose next ticks are quiet (Unit::quiet) is
    // not ticked until the cycle it names or until a link wakes it (an item it can see, a slot
    // it can fill); its quiet cycles are applied at once (Unit::skip) when it wakes. When every
    // unit is quiet the clock jumps to the first wake-up. Cycle counts, per-unit
    // busy/stall/idle cycles, every statistic and the watchdog are exactly as if every cycle
    // were ticked (tested by running with it off). Off while on_cycle_end is set.
    void set_fast_forward(bool on) { fast_forward_ = on; }
    bool fast_forward() const { return fast_forward_; }
    uint64_t skipped_cycles() const { return skipped_cycles_; }  // cycles jumped with every unit quiet

private:
    void check_new_link(const std::string& name, const LinkParams& params) const;
    void add_unit_ptr(std::unique_ptr<Unit> unit);
    bool others_done() const;
    void wake(Unit& unit, uint64_t cycle);  // applies its quiet cycles up to `cycle`
    void step_cycle();  // step() once started
    void wake_all();

    uint64_t watchdog_cycles_;
    std::vector<std::unique_ptr<Unit>> units_;
    std::vector<Unit*> ticked_;  // units_ (set by start())
    std::vector<std::unique_ptr<LinkBase>> links_;
    StatsRegistry stats_;
    struct UnitCounters {
        uint64_t* busy;
        uint64_t* stalled;
        uint64_t* idle;
    };
    std::vector<UnitCounters> unit_counters_;
    uint64_t* cycles_counter_ = nullptr;
    bool started_ = false;
    uint64_t cycle_ = 0;
    uint64_t clock_ = 0;  // the cycle being stepped, read by every link
    uint64_t activity_ = 0;       // pushes, pops and progress of the units the watchdog watches
    uint64_t free_activity_ = 0;  // those of free-running units and their links
    uint64_t last_activity_ = 0;
    uint64_t last_free_activity_ = 0;
    uint64_t last_activity_cycle_ = 0;
    bool fast_forward_ = true;
    bool sleep_enabled_ = false;  // inside run() with fast-forward on
    bool all_quiet_ = true;       // no unit stayed awake after its tick in the last step
    uint64_t progressing_sleepers_ = 0;
    uint64_t skipped_cycles_ = 0;
};

}  // namespace hab::ctl

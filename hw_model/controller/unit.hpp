#pragma once
// The base of every unit of the controller: a name, a tick per cycle, a state for traces and
// statistics, and what it waits on for the watchdog. Units talk only through Links.
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/controller/link.hpp"

namespace hab::ctl {

enum class UnitState : uint8_t {
    idle = 0,     // nothing to do
    busy = 1,     // did work this cycle
    stalled = 2,  // had work but could not do it (a full output link, a busy memory, a hazard)
};
const char* to_string(UnitState state);

class Unit {
public:
    explicit Unit(std::string name) : name_(std::move(name)) {}
    virtual ~Unit() = default;
    Unit(const Unit&) = delete;
    Unit& operator=(const Unit&) = delete;

    const std::string& name() const { return name_; }
    virtual void tick(uint64_t cycle) = 0;
    // What the unit is waiting on, in words (for the watchdog's report).
    virtual std::string waiting_on() const = 0;
    // True when the unit holds no unfinished work.
    virtual bool done() const = 0;
    // A unit that keeps working on its own clock (the display refresh). The watchdog ignores
    // its activity, and that of its links, while any other unit still has work.
    virtual bool free_running() const { return false; }

    // Fast-forward (Simulator::run, docs/controller.md#speed). A quiet tick pushes nothing,
    // pops nothing and changes nothing of the unit's state but its per-cycle counters and
    // countdowns. quiet(from), evaluated right after the unit's tick with the links' clock at
    // `from`: `until`, the first cycle >= `from` whose tick may not be quiet given that nothing
    // new becomes visible on its input links and nothing is popped from its output links
    // (the links wake the unit for those), the state of the quiet ticks, and whether they note
    // progress (the watchdog's). It may keep what skip() needs. skip(cycles) then applies that
    // many quiet ticks exactly (counters, countdowns, progress). The default never sleeps.
    struct Quiet {
        uint64_t until;
        UnitState state;
        bool progress;
    };
    virtual Quiet quiet(uint64_t from) { return Quiet{from, state_, false}; }
    virtual void skip(uint64_t cycles) { (void)cycles; }

    UnitState state() const { return state_; }
    uint64_t progress() const { return progress_; }
    // Set by Simulator::start(): a counter bumped with every note_progress() (the watchdog's).
    void set_progress_counter(uint64_t* counter) { progress_counter_ = counter; }

protected:
    void set_state(UnitState state) { state_ = state; }
    // A hint from tick(): the next tick (the next cycle) is certainly not quiet, so the
    // Simulator need not ask quiet() after this tick. Only a hint: a unit that is ticked when
    // it could have been skipped computes the same (fast-forward is exact either way).
    void stay_awake() { stay_awake_ = true; }
    void note_progress(uint64_t times = 1) {
        progress_ += times;
        *progress_counter_ += times;
    }
    void produces(LinkBase& link) { link.bind_producer(*this, &wake_); }
    void consumes(LinkBase& link) {
        link.bind_consumer(*this, &asleep_, &wake_);
        inputs_.push_back(&link);
    }

private:
    friend class Simulator;
    // Set by the Simulator when the unit is done, idle and all its input links are empty:
    // it is then not ticked (its cycles count as idle) until something is pushed to it.
    bool asleep_ = false;
    // Fast-forward: a quiet unit is not ticked before cycle wake_ (a push to it or a pop from
    // its outputs brings it earlier); its quiet cycles since sleep_from_ are applied (skip())
    // when it wakes.
    uint64_t wake_ = 0;
    uint64_t sleep_from_ = 0;
    bool sleeping_ = false;
    bool stay_awake_ = false;
    Quiet quiet_{0, UnitState::idle, false};
    // unit.<name>.{busy,stall,idle}_cycles by UnitState (set by Simulator::start()).
    uint64_t* state_counters_[3] = {nullptr, nullptr, nullptr};
    bool free_running_ = false;  // free_running(), cached by Simulator::start()
    std::vector<LinkBase*> inputs_;
    std::string name_;
    UnitState state_ = UnitState::idle;
    uint64_t progress_ = 0;
    uint64_t scratch_progress_ = 0;
    uint64_t* progress_counter_ = &scratch_progress_;
};

}  // namespace hab::ctl

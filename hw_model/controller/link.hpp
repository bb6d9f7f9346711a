#pragma once
// Typed point-to-point links between the controller's units (docs/controller.md).
//
// A Link<T> has a latency (an item pushed in cycle c is visible to the consumer from cycle
// c + latency_cycles on, never earlier), a bandwidth (at most items_per_cycle pushes per
// cycle) and a capacity (items in flight plus items waiting to be popped). Pushing into a
// full link, or beyond its bandwidth, throws naming the link: producers check can_push()
// first, and that is the back-pressure. Every link has exactly one producer and one consumer,
// bound by the units' constructors and checked by Simulator::start().
#include <cstdint>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>

namespace hab::ctl {

class Unit;

struct LinkParams {
    uint32_t latency_cycles = 1;   // >= 1
    uint32_t items_per_cycle = 1;  // >= 1
    uint32_t capacity = 4;         // >= 1
};

class LinkBase {
public:
    LinkBase(std::string name, const LinkParams& params);
    virtual ~LinkBase() = default;
    LinkBase(const LinkBase&) = delete;
    LinkBase& operator=(const LinkBase&) = delete;

    const std::string& name() const { return name_; }
    const LinkParams& params() const { return params_; }
    const Unit* producer() const { return producer_; }
    const Unit* consumer() const { return consumer_; }
    void bind_producer(const Unit& unit);
    // `asleep` is the consumer's sleep flag: every push clears it (see Simulator::step).
    void bind_consumer(const Unit& unit, bool* asleep);

    virtual size_t occupancy() const = 0;
    uint64_t pushes() const { return pushes_; }
    uint64_t pops() const { return pops_; }
    uint64_t activity() const { return pushes_ + pops_; }
    // Set by Simulator::start(): a counter bumped on every push and pop (the watchdog's).
    void set_activity_counter(uint64_t* counter) { activity_counter_ = counter; }
    uint64_t peak_occupancy() const { return peak_; }

    // "Links advance first": a link reads the cycle from its clock, which the Simulator
    // advances once per cycle before any unit ticks (Simulator::start() points every link at
    // its own clock); the per-cycle bandwidth budget restarts with each new cycle. A link
    // outside a Simulator (tests) is advanced by begin_cycle().
    void begin_cycle(uint64_t cycle) { own_clock_ = cycle; }
    void set_clock(const uint64_t* clock) { clock_ = clock; }
    uint64_t now() const { return *clock_; }

protected:
    [[noreturn]] void fail(const std::string& what) const;

    std::string name_;
    LinkParams params_;
    const Unit* producer_ = nullptr;
    const Unit* consumer_ = nullptr;
    bool* consumer_asleep_ = nullptr;
    bool no_sleeper_ = false;
    uint64_t own_clock_ = 0;
    const uint64_t* clock_ = &own_clock_;
    uint64_t push_cycle_ = UINT64_MAX;  // the cycle pushed_in_cycle_ counts for
    uint32_t pushed_in_cycle_ = 0;
    uint64_t pushes_ = 0;
    uint64_t pops_ = 0;
    uint64_t peak_ = 0;
    uint64_t scratch_activity_ = 0;
    uint64_t* activity_counter_ = &scratch_activity_;
};

template <class T>
class Link : public LinkBase {
public:
    using LinkBase::LinkBase;

    bool can_push() const {
        return items_.size() < params_.capacity && (push_cycle_ != now() || pushed_in_cycle_ < params_.items_per_cycle);
    }
    void push(T item) {
        if (items_.size() >= params_.capacity) {
            fail("push into a full link (capacity " + std::to_string(params_.capacity) + "): the producer must check can_push()");
        }
        const uint64_t cycle = now();
        if (push_cycle_ != cycle) {
            push_cycle_ = cycle;
            pushed_in_cycle_ = 0;
        }
        if (pushed_in_cycle_ >= params_.items_per_cycle) {
            fail("push beyond the bandwidth of " + std::to_string(params_.items_per_cycle) + " items per cycle");
        }
        items_.push_back(Entry{cycle + params_.latency_cycles, std::move(item)});
        ++pushed_in_cycle_;
        ++pushes_;
        ++*activity_counter_;
        *(consumer_asleep_ != nullptr ? consumer_asleep_ : &no_sleeper_) = false;
        if (items_.size() > peak_) peak_ = items_.size();
    }
    bool can_pop() const { return !items_.empty() && items_.front().ready_cycle <= now(); }
    const T& front() const {
        if (!can_pop()) fail("front() with no visible item");
        return items_.front().item;
    }
    T pop() {
        if (!can_pop()) fail("pop() with no visible item");
        T item = std::move(items_.front().item);
        items_.pop_front();
        ++pops_;
        ++*activity_counter_;
        return item;
    }
    size_t occupancy() const override { return items_.size(); }

private:
    struct Entry {
        uint64_t ready_cycle;
        T item;
    };
    std::deque<Entry> items_;
};

}  // namespace hab::ctl

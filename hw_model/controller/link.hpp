#pragma once
// Typed point-to-point links between the controller's units (docs/controller.md).
//
// A Link<T> has a latency (an item pushed in cycle c is visible to the consumer from cycle
// c + latency_cycles on, never earlier), a bandwidth (at most items_per_cycle pushes per
// cycle) and a capacity (items in flight plus items waiting to be popped). Pushing into a
// full link, or beyond its bandwidth, throws naming the link: producers check can_push()
// first, and that is the back-pressure. Every link has exactly one producer and one consumer,
// bound by the units' constructors and checked by Simulator::start().
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/controller/parameters.hpp"

namespace hab::ctl {

class Unit;

struct LinkParams {
    uint32_t latency_cycles = 1;   // >= 1
    uint32_t items_per_cycle = 1;  // >= 1
    uint32_t capacity = 4;         // >= 1
};
void declare_parameters(Parameters<LinkParams>& p);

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
    // `wake`: the unit's wake-up cycle (fast-forward): a pop wakes the producer now, a push
    // wakes the consumer when the item becomes visible. `asleep` is the consumer's sleep flag:
    // every push clears it (see Simulator::step).
    void bind_producer(const Unit& unit, uint64_t* wake);
    void bind_consumer(const Unit& unit, bool* asleep, uint64_t* wake);

    // Items in flight plus items waiting to be popped.
    size_t occupancy() const { return size_; }
    // No room for another item whatever the cycle (capacity, not bandwidth).
    bool full() const { return size_ >= params_.capacity; }
    // The cycle from which the oldest item is visible (UINT64_MAX when empty): every item
    // behind it becomes visible no earlier (fast-forward, Simulator::run).
    uint64_t head_ready_cycle() const { return head_ready_; }
    uint64_t pushes() const { return pops_ + size_; }
    uint64_t pops() const { return pops_; }
    uint64_t activity() const { return pushes() + pops_; }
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
    // Out of line and cold, so that push() and pop() stay small enough to inline.
    [[noreturn]] [[gnu::cold]] [[gnu::noinline]] void fail_full() const;
    [[noreturn]] [[gnu::cold]] [[gnu::noinline]] void fail_bandwidth() const;
    [[noreturn]] [[gnu::cold]] [[gnu::noinline]] void fail_empty(const char* operation) const;

    std::string name_;
    LinkParams params_;
    const Unit* producer_ = nullptr;
    const Unit* consumer_ = nullptr;
    bool no_sleeper_ = false;
    bool* consumer_asleep_ = &no_sleeper_;
    uint64_t no_wake_ = 0;
    uint64_t* producer_wake_ = &no_wake_;
    uint64_t* consumer_wake_ = &no_wake_;
    uint64_t own_clock_ = 0;
    const uint64_t* clock_ = &own_clock_;
    uint64_t push_cycle_ = UINT64_MAX;  // the cycle pushed_in_cycle_ counts for
    uint32_t pushed_in_cycle_ = 0;
    uint64_t pops_ = 0;
    uint64_t peak_ = 0;
    uint64_t scratch_activity_ = 0;
    uint64_t* activity_counter_ = &scratch_activity_;
    size_t size_ = 0;
    uint64_t head_ready_ = UINT64_MAX;
};

template <class T>
class Link : public LinkBase {
public:
    using LinkBase::LinkBase;

    bool can_push() const {
        return size_ < params_.capacity && (push_cycle_ != now() || pushed_in_cycle_ < params_.items_per_cycle);
    }
    void push(T item) {
        const size_t size = size_;
        if (size >= params_.capacity) fail_full();
        const uint64_t cycle = now();
        uint32_t pushed = push_cycle_ == cycle ? pushed_in_cycle_ : 0;
        if (pushed >= params_.items_per_cycle) fail_bandwidth();
        if (size == ring_size_) grow();
        const uint64_t ready = cycle + params_.latency_cycles;
        Entry& slot = ring_[(head_ + size) & mask_];
        slot.ready_cycle = ready;
        slot.item = std::move(item);
        if (size == 0) head_ready_ = ready;
        size_ = size + 1;
        push_cycle_ = cycle;
        pushed_in_cycle_ = pushed + 1;
        if (size + 1 > peak_) peak_ = size + 1;
        // The stores through pointers last (they may alias anything).
        if (ready < *consumer_wake_) *consumer_wake_ = ready;
        ++*activity_counter_;
        *consumer_asleep_ = false;
    }
    bool can_pop() const { return head_ready_ <= now(); }
    const T& front() const {
        if (!can_pop()) fail_empty("front()");
        return ring_[head_].item;
    }
    T pop() {
        if (!can_pop()) fail_empty("pop()");
        const uint64_t cycle = now();
        const size_t head = head_;
        T item = std::move(ring_[head].item);
        const size_t next = (head + 1) & mask_;
        const size_t size = size_ - 1;
        head_ = next;
        size_ = size;
        head_ready_ = size == 0 ? UINT64_MAX : ring_[next].ready_cycle;
        ++pops_;
        if (cycle < *producer_wake_) *producer_wake_ = cycle;
        ++*activity_counter_;
        return item;
    }

private:
    struct Entry {
        uint64_t ready_cycle = 0;
        T item{};
    };
    // A ring of preallocated entries (a power of two, up to the capacity rounded up), grown by
    // doubling only while a link fills up for the first time: no allocation per item.
    void grow() {
        size_t n = ring_.empty() ? 1 : ring_.size() * 2;
        if (ring_.empty()) {
            const size_t want = std::min<size_t>(params_.capacity, 64);
            while (n < want) n *= 2;
        }
        std::vector<Entry> bigger(n);
        for (size_t i = 0; i < size_; ++i) bigger[i] = std::move(ring_[(head_ + i) & mask_]);
        ring_ = std::move(bigger);
        ring_size_ = n;
        head_ = 0;
        mask_ = n - 1;
    }

    std::vector<Entry> ring_;
    size_t ring_size_ = 0;
    size_t head_ = 0;
    size_t mask_ = 0;
};

}  // namespace hab::ctl

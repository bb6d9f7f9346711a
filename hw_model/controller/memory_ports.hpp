#pragma once
// What the on-chip memories (the level store, the record cache) share: responses due at a
// cycle, pushed to their clients in due order; the round-robin start of their clients' requests;
// slots of a pool reused through a free list.
#include <cstdint>
#include <functional>
#include <queue>
#include <vector>

#include "hw_model/controller/link.hpp"
#include "hw_model/controller/messages.hpp"

namespace hab::ctl {

// Responses scheduled for a cycle, delivered in that order (ties: the order scheduled). The
// head waits while its client's link is full, and the ones behind it with it.
class DueResponses {
public:
    struct Due {
        uint64_t cycle;
        uint64_t order;
        uint32_t client;
        MemResponse response;
        bool operator>(const Due& o) const { return cycle != o.cycle ? cycle > o.cycle : order > o.order; }
    };
    void schedule(uint64_t cycle, uint32_t client, MemResponse response) { queue_.push(Due{cycle, order_++, client, response}); }
    bool empty() const { return queue_.empty(); }
    size_t size() const { return queue_.size(); }
    const Due& next() const { return queue_.top(); }
    // Pushes the responses due by `cycle` while their links take them; `link(client)` gives a
    // client's response link. Returns whether one was pushed; `blocked` says the head waits.
    template <class LinkOf>
    bool deliver(uint64_t cycle, LinkOf link, bool& blocked) {
        bool pushed = false;
        blocked = false;
        while (!queue_.empty() && queue_.top().cycle <= cycle) {
            Link<MemResponse>& out = link(queue_.top().client);
            if (!out.can_push()) {
                blocked = true;
                break;
            }
            out.push(queue_.top().response);
            queue_.pop();
            pushed = true;
        }
        return pushed;
    }

private:
    std::priority_queue<Due, std::vector<Due>, std::greater<Due>> queue_;
    uint64_t order_ = 0;
};

// Offers up to `ports` starts a cycle to `clients` clients round-robin from `next`;
// `try_start(c)` starts client c's head request if it can. Returns the client to begin with next
// cycle: the one after the first that started (unchanged when none did).
template <class TryStart>
size_t serve_round_robin(size_t next, size_t clients, uint32_t ports, TryStart&& try_start) {
    uint32_t started = 0;
    size_t first_unserved = next;
    bool advanced = false;
    for (size_t k = 0, c = next; k < clients && started < ports; ++k, c = c + 1 == clients ? 0 : c + 1) {
        if (!try_start(c)) continue;
        ++started;
        if (!advanced) {
            first_unserved = c + 1 == clients ? 0 : c + 1;
            advanced = true;
        }
    }
    return first_unserved;
}

// A slot of `pool` for a new entry: one from `free` when there is one, else a new one.
template <class T>
uint32_t take_slot(std::vector<T>& pool, std::vector<uint32_t>& free) {
    if (free.empty()) {
        pool.emplace_back();
        return static_cast<uint32_t>(pool.size() - 1);
    }
    const uint32_t slot = free.back();
    free.pop_back();
    return slot;
}

}  // namespace hab::ctl

#pragma once
// Test units around the controller's memories: a client that replays a list of requests and
// records when each was issued and answered, and the "every unit done" condition of a run.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/simulator.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::test {

inline bool all_done(const ctl::Simulator& sim) {
    for (const auto& u : sim.units()) {
        if (!u->done()) return false;
    }
    return true;
}

// Issues `requests` as fast as the link takes them, or, `serial`, one at a time (the next once
// the last one's response is in); records the cycle of each issue and each response seen.
class MemoryClient : public ctl::Unit {
public:
    MemoryClient(std::string name, ctl::Link<ctl::MemRequest>& out, ctl::Link<ctl::MemResponse>& in,
                 std::vector<ctl::MemRequest> requests, bool serial = false)
        : Unit(std::move(name)), out_(out), in_(in), requests_(std::move(requests)), serial_(serial) {
        produces(out_);
        consumes(in_);
    }
    void tick(uint64_t cycle) override {
        while (in_.can_pop()) {
            in_.pop();
            response_cycles.push_back(cycle);
            waiting_ = false;
        }
        if (!waiting_ && next_ < requests_.size() && out_.can_push()) {
            out_.push(requests_[next_++]);
            issue_cycles.push_back(cycle);
            waiting_ = serial_;
        }
        set_state(done() ? ctl::UnitState::idle : ctl::UnitState::busy);
    }
    std::string waiting_on() const override { return "responses"; }
    bool done() const override { return response_cycles.size() == requests_.size(); }
    std::vector<uint64_t> issue_cycles;
    std::vector<uint64_t> response_cycles;

private:
    ctl::Link<ctl::MemRequest>& out_;
    ctl::Link<ctl::MemResponse>& in_;
    std::vector<ctl::MemRequest> requests_;
    size_t next_ = 0;
    bool serial_;
    bool waiting_ = false;
};

}  // namespace hab::test

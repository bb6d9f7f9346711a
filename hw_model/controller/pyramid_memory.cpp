#include "hw_model/controller/pyramid_memory.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

PyramidMemory::PyramidMemory(std::string name, const MemoryConfig& config, std::vector<Client> clients, StatsRegistry& stats)
    : Unit(std::move(name)),
      config_(config),
      clients_(std::move(clients)),
      bank_free_(config.banks, 0),
      reads_(stats.add_counter("memory.reads")),
      writes_(stats.add_counter("memory.writes")),
      read_bytes_(stats.add_counter("memory.read_bytes")),
      write_bytes_(stats.add_counter("memory.write_bytes")),
      bank_conflict_cycles_(stats.add_counter("memory.bank_conflict_cycles")),
      bus_busy_cycles_(stats.add_counter("memory.bus_busy_cycles")),
      response_stall_cycles_(stats.add_counter("memory.response_stall_cycles")) {
    if (config_.banks < 1 || config_.bytes_per_cycle < 1 || config_.latency_cycles < 1 || config_.bank_interleave_bytes < 1) {
        throw std::invalid_argument("memory: banks, bytes_per_cycle, latency_cycles and bank_interleave_bytes must be >= 1");
    }
    if (clients_.size() > 64) throw std::invalid_argument("memory: at most 64 clients");
    const auto pow2 = [](uint32_t v) { return (v & (v - 1)) == 0; };
    power_of_two_ = pow2(config_.banks) && pow2(config_.bank_interleave_bytes);
    while ((uint64_t{1} << interleave_shift_) < config_.bank_interleave_bytes) ++interleave_shift_;
    for (const Client& c : clients_) {
        consumes(*c.requests);
        produces(*c.responses);
        client_counters_.push_back(ClientCounters{&stats.add_counter("memory." + c.name + ".reads"),
                                                  &stats.add_counter("memory." + c.name + ".writes"),
                                                  &stats.add_counter("memory." + c.name + ".bank_conflict_cycles")});
    }
}

void PyramidMemory::tick(uint64_t cycle) {
    if (in_flight_.empty() && bus_free_ <= cycle) {
        bool requests = false;
        for (const Client& c : clients_) requests = requests || c.requests->occupancy() > 0;
        if (!requests) {
            set_state(UnitState::idle);
            return;
        }
    }
    bool worked = false;
    bool stalled = false;
    // Responses due now, in order of completion.
    while (!in_flight_.empty() && in_flight_.front().complete_cycle <= cycle) {
        InFlight& f = in_flight_.front();
        Link<MemResponse>& out = *clients_[f.client].responses;
        if (!out.can_push()) {
            ++response_stall_cycles_;
            stalled = true;
            break;
        }
        out.push(f.response);
        in_flight_.pop_front();
        worked = true;
    }
    if (bus_free_ > cycle) ++bus_busy_cycles_;
    // Start at most one request: the bus carries one beat per cycle.
    if (bus_free_ <= cycle) {
        for (size_t k = 0; k < clients_.size(); ++k) {
            size_t c = next_client_ + k;
            if (c >= clients_.size()) c -= clients_.size();
            Link<MemRequest>& in = *clients_[c].requests;
            if (!in.can_pop()) continue;
            const MemRequest& r = in.front();
            const uint32_t bank = bank_of(r.address);
            if (bank_free_[bank] > cycle) {
                ++bank_conflict_cycles_;
                ++*client_counters_[c].bank_conflict_cycles;
                stalled = true;
                continue;
            }
            const MemRequest request = in.pop();
            const uint32_t bytes = std::max<uint32_t>(request.bytes, 1);
            const uint64_t beats = (bytes + config_.bytes_per_cycle - 1) / config_.bytes_per_cycle;
            bus_free_ = cycle + beats;
            bank_free_[bank] = cycle + std::max<uint64_t>(config_.bank_busy_cycles, beats);
            in_flight_.push_back(InFlight{cycle + config_.latency_cycles + beats - 1, c, MemResponse{request.op, request.tag}});
            if (request.op == MemOp::read) {
                ++reads_;
                read_bytes_ += request.bytes;
                ++*client_counters_[c].reads;
            } else {
                ++writes_;
                write_bytes_ += request.bytes;
                ++*client_counters_[c].writes;
            }
            next_client_ = c + 1 == clients_.size() ? 0 : c + 1;
            worked = true;
            stalled = false;
            break;
        }
    } else {
        worked = true;
    }
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : in_flight_.empty() ? UnitState::idle : UnitState::busy);
}

PyramidMemory::Examined PyramidMemory::examine(uint64_t cycle) const {
    Examined q;
    q.until = UINT64_MAX;
    const auto bound = [&](uint64_t c) { q.until = std::min(q.until, c); };
    if (!in_flight_.empty()) {
        const InFlight& f = in_flight_.front();
        if (f.complete_cycle > cycle) {
            bound(f.complete_cycle);
        } else if (!clients_[f.client].responses->full()) {
            q.until = cycle;  // a response to push
            return q;
        } else {
            q.response_stall = true;  // until its client pops (an event of another unit)
        }
    }
    if (bus_free_ > cycle) {
        q.bus_busy = true;
        bound(bus_free_);
    } else {
        for (size_t c = 0; c < clients_.size(); ++c) {
            const Link<MemRequest>& in = *clients_[c].requests;
            if (!in.can_pop()) continue;
            const uint64_t bank_free = bank_free_[bank_of(in.front().address)];
            if (bank_free <= cycle) {
                q.until = cycle;  // a request to start
                return q;
            }
            q.blocked |= uint64_t{1} << c;
            bound(bank_free);
        }
    }
    const bool stalled = q.response_stall || q.blocked != 0;
    q.state = q.bus_busy ? UnitState::busy : stalled ? UnitState::stalled : in_flight_.empty() ? UnitState::idle : UnitState::busy;
    return q;
}

Unit::Quiet PyramidMemory::quiet(uint64_t from) {
    quiet_ = examine(from);
    return Quiet{quiet_.until, quiet_.state, false};
}

void PyramidMemory::skip(uint64_t n) {
    const Examined& q = quiet_;
    if (q.response_stall) response_stall_cycles_ += n;
    if (q.bus_busy) bus_busy_cycles_ += n;
    for (size_t c = 0; c < clients_.size(); ++c) {
        if ((q.blocked >> c & 1) == 0) continue;
        bank_conflict_cycles_ += n;
        *client_counters_[c].bank_conflict_cycles += n;
    }
}

bool PyramidMemory::done() const {
    for (const InFlight& f : in_flight_) {
        const Unit* client = clients_[f.client].requests->producer();
        if (client == nullptr || !client->free_running()) return false;
    }
    return true;
}

std::string PyramidMemory::waiting_on() const {
    if (in_flight_.empty()) return "requests from its clients";
    return std::to_string(in_flight_.size()) + " access(es) in flight, next completes at cycle " +
           std::to_string(in_flight_.front().complete_cycle);
}

}  // namespace hab::ctl

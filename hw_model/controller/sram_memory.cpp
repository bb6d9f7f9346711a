#include "hw_model/controller/sram_memory.hpp"

#include "hw_model/controller/memory_energy.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

void declare_parameters(Parameters<SramConfig>& p) {
    p.whole("bytes", &SramConfig::bytes, 0, uint64_t{1} << 40,
            "on-chip level store size; 0: none (see [On-chip level store](#on-chip-level-store))");
    p.whole("ports", &SramConfig::ports, 1, 64, "requests started per cycle");
    p.whole("banks", &SramConfig::banks, 1, 1024, "banks");
    p.whole("latency_cycles", &SramConfig::latency_cycles, 1, kMaxCount, "accept -> response pushed, one beat");
    p.whole("bytes_per_cycle", &SramConfig::bytes_per_cycle, 1, kMaxCount, "a port's width: one beat");
    p.whole("bank_interleave_bytes", &SramConfig::bank_interleave_bytes, 1, kMaxCount, "bank interleaving granule");
    p.choice("policy", &SramConfig::policy, {"coarsest-first", "fill"},
             "which levels it holds: the coarsest that fit in order, or every level that fits");
    // The resolved configuration holds the figure the energy model uses.
    p.number("read_pj_per_bit", &SramConfig::read_pj_per_bit, 0, 1e6,
             "energy per bit read; 0: Horowitz's figure for `bytes` (see [Energy](#energy))")
        .written_as([](const SramConfig& c) { return sram_energy_figures(c).read_pj_per_bit; });
    p.number("write_pj_per_bit", &SramConfig::write_pj_per_bit, 0, 1e6,
             "energy per bit written; 0: Horowitz's figure for `bytes`")
        .written_as([](const SramConfig& c) { return sram_energy_figures(c).write_pj_per_bit; });
}

SramMemory::SramMemory(std::string name, const SramConfig& config, std::vector<Client> clients, StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      clients_(std::move(clients)),
      bank_free_(config.banks, 0),
      reads_(stats.counter("reads")),
      writes_(stats.counter("writes")),
      read_bytes_(stats.counter("read_bytes")),
      write_bytes_(stats.counter("write_bytes")),
      bank_conflict_cycles_(stats.counter("bank_conflict_cycles")),
      response_stall_cycles_(stats.counter("response_stall_cycles")) {
    if (config_.banks < 1 || config_.ports < 1 || config_.latency_cycles < 1 || config_.bytes_per_cycle < 1 ||
        config_.bank_interleave_bytes < 1) {
        throw std::invalid_argument("sram: banks, ports, latency_cycles, bytes_per_cycle and bank_interleave_bytes must be >= 1");
    }
    for (const Client& c : clients_) {
        consumes(*c.requests);
        produces(*c.responses);
        client_reads_.push_back(&stats.counter(c.name + ".reads"));
        client_writes_.push_back(&stats.counter(c.name + ".writes"));
        client_read_bytes_.push_back(&stats.counter(c.name + ".read_bytes"));
        client_write_bytes_.push_back(&stats.counter(c.name + ".write_bytes"));
    }
}

void SramMemory::tick(uint64_t cycle) {
    bool stalled = false;
    bool worked = in_flight_.deliver(cycle, [&](uint32_t c) -> Link<MemResponse>& { return *clients_[c].responses; }, stalled);
    if (stalled) ++response_stall_cycles_;
    next_client_ = serve_round_robin(next_client_, clients_.size(), config_.ports, [&](size_t c) {
        Link<MemRequest>& in = *clients_[c].requests;
        if (!in.can_pop()) return false;
        const uint32_t bank = bank_of(in.front().address);
        if (bank_free_[bank] > cycle) {
            ++bank_conflict_cycles_;
            stalled = true;
            return false;
        }
        const MemRequest r = in.pop();
        const uint64_t beats = (uint64_t{std::max<uint32_t>(r.bytes, 1)} + config_.bytes_per_cycle - 1) / config_.bytes_per_cycle;
        bank_free_[bank] = cycle + beats;
        in_flight_.schedule(cycle + config_.latency_cycles + beats - 1, static_cast<uint32_t>(c), MemResponse{r.op, r.tag});
        (r.op == MemOp::read ? reads_ : writes_) += 1;
        (r.op == MemOp::read ? read_bytes_ : write_bytes_) += r.bytes;
        *(r.op == MemOp::read ? client_reads_ : client_writes_)[c] += 1;
        *(r.op == MemOp::read ? client_read_bytes_ : client_write_bytes_)[c] += r.bytes;
        worked = true;
        return true;
    });
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : in_flight_.empty() ? UnitState::idle : UnitState::busy);
}

Unit::Quiet SramMemory::quiet(uint64_t from) {
    uint64_t until = UINT64_MAX;
    response_stall_ = false;
    blocked_heads_ = 0;
    if (!in_flight_.empty()) {
        const DueResponses::Due& f = in_flight_.next();
        if (f.cycle > from) {
            until = f.cycle;
        } else if (!clients_[f.client].responses->full()) {
            return Quiet{from, state(), false};
        } else {
            response_stall_ = true;  // until its client pops
        }
    }
    for (const Client& c : clients_) {
        if (!c.requests->can_pop()) continue;
        const uint64_t free = bank_free_[bank_of(c.requests->front().address)];
        if (free <= from) return Quiet{from, state(), false};
        ++blocked_heads_;
        until = std::min(until, free);
    }
    const UnitState s = response_stall_ || blocked_heads_ > 0 ? UnitState::stalled : in_flight_.empty() ? UnitState::idle : UnitState::busy;
    return Quiet{until, s, false};
}

void SramMemory::skip(uint64_t cycles) {
    if (response_stall_) response_stall_cycles_ += cycles;
    bank_conflict_cycles_ += cycles * blocked_heads_;
}

std::string SramMemory::waiting_on() const {
    if (in_flight_.empty()) return "requests from its clients";
    return std::to_string(in_flight_.size()) + " SRAM access(es) in flight, next completes at cycle " +
           std::to_string(in_flight_.next().cycle);
}

}  // namespace hab::ctl

#pragma once
// SramMemory: the on-chip level store (memory.sram, docs/controller.md#on-chip-level-store):
// the pyramid's coarse levels that fit, behind the MemoryRouter. Banks, ports, a latency, a
// port width:
// - up to `ports` requests start per cycle (clients taken round-robin, the head of each
//   client's link), each in a free bank (address / bank_interleave_bytes mod banks);
// - a request of B bytes is beats = ceil(B / bytes_per_cycle) cycles on its port and in its
//   bank; its response is pushed at t + latency_cycles + beats - 1 (as the flat memory's).
// Statistics under "sram.": reads, writes, read_bytes, write_bytes, bank_conflict_cycles, per
// client sram.<client>.reads|writes.
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/controller/memory_ports.hpp"
#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

// The on-chip level store (docs/controller.md#on-chip-level-store): an SRAM holding the records
// of whichever levels fit, by `policy`; 0 bytes: none (every record in the pyramid memory).
struct SramConfig {
    uint64_t bytes = 0;
    uint32_t ports = 2;                   // requests started per cycle
    uint32_t banks = 8;
    uint32_t latency_cycles = 2;          // accept -> response pushed, one beat
    uint32_t bytes_per_cycle = 32;        // a port's width: one beat
    uint32_t bank_interleave_bytes = 32;
    std::string policy = "coarsest-first";  // or "fill": every level that fits, coarse to fine
    // Energy per bit read and written (memory_energy.hpp); 0: Horowitz's figure for `bytes`.
    double read_pj_per_bit = 0;
    double write_pj_per_bit = 0;
};
void declare_parameters(Parameters<SramConfig>& p);

class SramMemory : public Unit {
public:
    struct Client {
        std::string name;
        Link<MemRequest>* requests;
        Link<MemResponse>* responses;
    };
    SramMemory(std::string name, const SramConfig& config, std::vector<Client> clients, StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return in_flight_.empty(); }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

private:
    SramConfig config_;
    std::vector<Client> clients_;
    std::vector<uint64_t> bank_free_;
    size_t next_client_ = 0;
    DueResponses in_flight_;
    uint64_t blocked_heads_ = 0;  // in the quiet stretch: heads waiting for their banks
    bool response_stall_ = false;
    uint64_t& reads_;
    uint64_t& writes_;
    uint64_t& read_bytes_;
    uint64_t& write_bytes_;
    uint64_t& bank_conflict_cycles_;
    uint64_t& response_stall_cycles_;
    std::vector<uint64_t*> client_reads_;
    std::vector<uint64_t*> client_writes_;
    std::vector<uint64_t*> client_read_bytes_;
    std::vector<uint64_t*> client_write_bytes_;

    uint32_t bank_of(uint64_t address) const {
        return static_cast<uint32_t>((address / config_.bank_interleave_bytes) % config_.banks);
    }
};

}  // namespace hab::ctl

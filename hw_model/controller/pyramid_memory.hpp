#pragma once
// PyramidMemory: the timing of the pyramid's memory (the contents are the PyramidStore the
// clients update when their responses arrive). Banks, an access latency, a data bus of
// bytes_per_cycle, bank conflicts; one request link and one response link per client.
//
// Timing, per request of B bytes (beats = ceil(B / bytes_per_cycle)):
// - it starts in the first cycle t at which it is visible at the head of its client's link,
//   the bus is free and its bank (address / bank_interleave_bytes mod banks) is free; one
//   request starts per cycle at most, clients taken round-robin;
// - the bus is then busy for `beats` cycles and the bank for max(bank_busy_cycles, beats);
// - its response is pushed at t + latency_cycles + beats - 1 (visible to the client after the
//   response link's latency). An isolated one-beat access is therefore latency_cycles from
//   the cycle the memory sees it to the cycle it pushes the response, and the peak rate is
//   one beat, bytes_per_cycle bytes, per cycle.
//
// With memory.kind "dram" the timing is DramTiming's instead (dram_timing.hpp): one request
// taken per cycle (clients round-robin) while fewer than queue_depth are in flight, its
// response pushed when its last burst is done; responses of different banks and channels may
// overtake each other.
#include <cstdint>
#include <memory>
#include <queue>
#include <algorithm>
#include <string>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/record_cache.hpp"
#include "hw_model/controller/sram_memory.hpp"
#include "hw_model/controller/dram_timing.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

struct MemoryConfig {
    // "flat": the banked memory below (latency, bus, bank conflicts); "dram": DramTiming with
    // `dram` (channels, ranks, banks, rows, open pages, refresh: docs/controller.md#dram).
    std::string kind = "flat";
    DramConfig dram;
    SramConfig sram;
    CacheConfig cache;  // the record cache above this memory (record_cache.hpp); 0 bytes: none
    // The record layout: false drops the 8 bytes of depth min/max each record carries from the
    // model's first layout (nothing reads them; criterion 4 reads the Z pyramid).
    bool record_depth_words = true;
    // false: records without the per-channel min and max (6 words); only for m = 0, the
    // accumulation buffer, which makes no decisions (refused otherwise when the run starts).
    bool record_min_max = true;
    // The order of the per-pixel regions: "raster", or "level" (the points of Λ_0 first, then
    // Λ_1 \ Λ_0, …: a level's points one slice each, so an on-chip level store can hold them).
    std::string record_order = "raster";
    uint32_t banks = 8;
    uint32_t latency_cycles = 20;         // accept -> response pushed, for one beat
    uint32_t bytes_per_cycle = 64;        // data bus width: one beat
    uint32_t bank_busy_cycles = 2;        // a bank accepts a new access this many cycles after the last
    uint32_t bank_interleave_bytes = 64;  // consecutive blocks of this size go to consecutive banks
};
void declare_parameters(Parameters<MemoryConfig>& p);

class PyramidMemory : public Unit {
public:
    struct Client {
        std::string name;
        Link<MemRequest>* requests;
        Link<MemResponse>* responses;
    };

    // clock_mhz: the controller's clock, in which a DRAM's timing is counted.
    PyramidMemory(std::string name, const MemoryConfig& config, std::vector<Client> clients, StatsScope stats,
                  double clock_mhz);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    // Accesses in flight for a free-running client (the scan-out's display reads) are not
    // unfinished work: the watchdog then counts that client's progress as movement.
    bool done() const override;
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

    uint32_t bank_of(uint64_t address) const {
        if (power_of_two_) return static_cast<uint32_t>((address >> interleave_shift_) & (config_.banks - 1));
        return static_cast<uint32_t>((address / config_.bank_interleave_bytes) % config_.banks);
    }

private:
    struct InFlight {
        uint64_t complete_cycle;
        uint32_t client;
        MemResponse response;
    };
    struct ClientCounters {
        uint64_t* reads;
        uint64_t* writes;
        uint64_t* read_bytes;
        uint64_t* write_bytes;
        uint64_t* bank_conflict_cycles;
    };

    // What a tick at `cycle` would do if it did nothing (fast-forward): quiet until `until`.
    struct Examined {
        uint64_t until = 0;
        bool response_stall = false;
        bool bus_busy = false;
        uint64_t blocked = 0;  // bit c: client c's visible request waits for its bank
        UnitState state = UnitState::idle;
    };
    Examined examine(uint64_t cycle) const;
    Examined quiet_;  // of the current quiet stretch

    uint64_t beats_of(uint32_t bytes) {
        if (bytes != last_bytes_) {
            last_bytes_ = bytes;
            last_beats_ = (uint64_t{std::max<uint32_t>(bytes, 1)} + config_.bytes_per_cycle - 1) / config_.bytes_per_cycle;
        }
        return last_beats_;
    }
    // The accesses in flight: a ring of preallocated entries (a power of two), in order of
    // completion (complete_cycle is non-decreasing, see above), grown by doubling.
    const InFlight& front() const { return in_flight_[head_]; }
    void push_in_flight(const InFlight& f) {
        if (size_ == in_flight_.size()) grow_in_flight();
        in_flight_[(head_ + size_) & mask_] = f;
        ++size_;
    }
    void grow_in_flight();

    // memory.kind "dram".
    void tick_dram(uint64_t cycle);
    Examined examine_dram(uint64_t cycle) const;
    struct DueLater {  // a min-heap on (complete_cycle, order taken)
        bool operator()(const std::pair<InFlight, uint64_t>& a, const std::pair<InFlight, uint64_t>& b) const {
            return a.first.complete_cycle != b.first.complete_cycle ? a.first.complete_cycle > b.first.complete_cycle
                                                                    : a.second > b.second;
        }
    };
    struct Dram {
        DramTiming timing;
        std::priority_queue<std::pair<InFlight, uint64_t>, std::vector<std::pair<InFlight, uint64_t>>, DueLater> in_flight;
        uint64_t taken = 0;
        uint64_t& row_hits;
        uint64_t& row_misses;
        uint64_t& row_conflicts;
        uint64_t& refresh_waits;
        uint64_t& queue_full_cycles;
        uint64_t& read_bursts;
        uint64_t& write_bursts;
        struct ClientBursts {
            uint64_t* activates;
            uint64_t* read_bursts;
            uint64_t* write_bursts;
        };
        std::vector<ClientBursts> clients;
    };
    std::unique_ptr<Dram> dram_;
    // Pushes a due response to its client; false (a response-stall cycle counted) when the
    // client's link has no room.
    bool push_response(const InFlight& f) {
        Link<MemResponse>& out = *responses_[f.client];
        if (!out.can_push()) {
            ++response_stall_cycles_;
            return false;
        }
        out.push(f.response);
        watched_in_flight_ -= client_free_running_[f.client] ^ 1;
        return true;
    }
    void count_request(size_t client, const MemRequest& request) {  // inline: the flat memory's hot path
        const ClientCounters& counters = client_counters_[client];
        if (request.op == MemOp::read) {
            ++reads_;
            read_bytes_ += request.bytes;
            ++*counters.reads;
            *counters.read_bytes += request.bytes;
        } else {
            ++writes_;
            write_bytes_ += request.bytes;
            ++*counters.writes;
            *counters.write_bytes += request.bytes;
        }
    }

    MemoryConfig config_;
    bool power_of_two_ = false;  // banks and interleave powers of two: shifts instead of divisions
    int interleave_shift_ = 0;
    std::vector<Client> clients_;
    // Per client, for the tick: its links, whether it is free-running, its counters.
    std::vector<Link<MemRequest>*> requests_;
    std::vector<Link<MemResponse>*> responses_;
    std::vector<uint8_t> client_free_running_;
    std::vector<uint64_t> bank_free_;
    uint64_t bus_free_ = 0;
    size_t next_client_ = 0;
    std::vector<InFlight> in_flight_;
    size_t head_ = 0;
    size_t size_ = 0;
    size_t mask_ = 0;
    size_t watched_in_flight_ = 0;  // accesses in flight for clients that are not free-running
    uint32_t last_bytes_ = UINT32_MAX;
    uint64_t last_beats_ = 0;

    uint64_t& reads_;
    uint64_t& writes_;
    uint64_t& read_bytes_;
    uint64_t& write_bytes_;
    uint64_t& bank_conflict_cycles_;
    uint64_t& bus_busy_cycles_;
    uint64_t& response_stall_cycles_;
    std::vector<ClientCounters> client_counters_;
};

}  // namespace hab::ctl

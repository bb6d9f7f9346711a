#pragma once
// DramTiming: the timing of a DRAM behind the pyramid memory (memory.kind "dram",
// docs/controller.md#dram). Channels, ranks, banks and rows with an open-page policy, each
// channel's data bus, and all-bank refresh; requests are served first come, first served per
// bank (no reordering), each as the commands its bank's state needs:
// - row hit (its row open):             CAS; data after tCL (tCWL for a write)
// - row miss (no row open in the bank):  ACT, tRCD later CAS
// - row conflict (another row open):     PRE (not before tRAS after that row's ACT, nor tWR
//                                         after its last write data), tRP later ACT, tRCD later CAS
// then the data burst(s), tBURST each, in the first gap of the channel's data bus that holds
// them (a later request to another bank may take a gap before an earlier one's data). So an isolated row
// hit read is done tCL + tBURST after it arrives, a miss tRCD + tCL + tBURST, a conflict
// tRP + tRCD + tCL + tBURST, and back-to-back hits stream at one burst per tBURST. Every rank
// refreshes every tREFI: it waits until its banks may precharge, closes every row and is busy
// tRFC. Times are controller cycles: each parameter given in DRAM clocks of tCK ns is rounded
// up to whole controller cycles (clock_mhz). Not modelled: tRRD, tFAW, bank groups, the
// command bus, read-write turnaround (a memory engineer's next additions: one rule each).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hw_model/controller/parameters.hpp"

namespace hab::ctl {

// The datasheet currents the energy model (memory_energy.hpp) reads, one entry per supply
// rail (LPDDR4 has two core rails, VDD1 and VDD2; HBM2 one), in mA per channel and rank.
struct DramSupply {
    double volts = 0;
    double idd0 = 0;   // one bank activating and precharging every tRC
    double idd2n = 0;  // precharge standby
    double idd3n = 0;  // active standby
    double idd4r = 0;  // burst read
    double idd4w = 0;  // burst write
    double idd5 = 0;   // all-bank refresh burst (during tRFC)
};

struct DramConfig {
    std::string preset = "lpddr4-3200";  // where the defaults came from (docs/controller.md cites them)
    double tck_ns = 0.625;               // the DRAM clock period the t* below count
    uint32_t channels = 4;
    uint32_t ranks = 1;
    uint32_t banks = 8;              // per rank
    uint32_t rows = 32768;           // per bank
    uint32_t row_bytes = 2048;       // a row (page) of one bank in one channel
    uint32_t burst_bytes = 32;       // one burst on one channel's data bus
    uint32_t queue_depth = 32;       // requests in flight at most (the transaction queue)
    std::string address_mapping = "ro-ra-ba-co-ch";  // fields from the most to the least significant
    // In DRAM clocks.
    uint32_t t_burst = 8;
    uint32_t t_cl = 32;
    uint32_t t_cwl = 18;
    uint32_t t_rcd = 29;
    uint32_t t_rp = 27;
    uint32_t t_ras = 68;
    uint32_t t_wr = 28;
    uint32_t t_refi = 6247;
    uint32_t t_rfc = 288;
    // Micron's 6 Gb LPDDR4-3200 x16 channel (DRAMPower's memspec MICRON_6Gb_LPDDR4-3200_32bit_A;
    // docs/controller.md#energy cites it): VDD1 and VDD2.
    std::vector<DramSupply> supplies = {{1.8, 3.5, 2.0, 2.25, 2.25, 2.25, 10.0}, {1.1, 45.0, 27.0, 30.0, 275.0, 210.0, 90.0}};
};

// The presets' figures (docs/controller.md#dram cites them): "lpddr4-3200", "hbm2".
// Throws std::invalid_argument listing the presets for any other name.
DramConfig dram_preset(const std::string& name);
// Checks sizes (powers of two where the mapping needs them) and the mapping's fields; throws
// std::invalid_argument naming the key.
void check_dram_config(const DramConfig& config);
// memory.dram's keys: "preset" first (its figures, then the keys given override them).
void declare_parameters(Parameters<DramConfig>& p);

class DramTiming {
public:
    // The parameters in controller cycles.
    struct Cycles {
        uint64_t burst, cl, cwl, rcd, rp, ras, wr, refi, rfc;
    };
    struct Location {
        uint32_t channel = 0, rank = 0, bank = 0, column = 0;
        uint64_t row = 0;
    };
    enum class Row : uint8_t { hit, miss, conflict };
    struct Access {
        Row row = Row::hit;
        uint32_t bursts = 1;
        uint64_t data_start = 0;  // the first burst on the data bus
        uint64_t done = 0;        // the cycle after the last burst: the response is due then
        bool refresh_wait = false;  // it waited for a refresh
    };

    DramTiming(const DramConfig& config, double controller_clock_mhz);

    const Cycles& cycles() const { return cycles_; }
    Location locate(uint64_t address) const;
    // Serves a request of `bytes` at `address` that the memory takes at `cycle` (cycles must
    // not decrease from one call to the next).
    Access access(uint64_t cycle, uint64_t address, uint32_t bytes, bool write);
    uint64_t refreshes() const { return refreshes_; }
    // Cycles a channel's data bus carried bursts, summed over the channels.
    uint64_t data_bus_cycles() const { return data_bus_cycles_; }
    uint32_t channels() const { return config_.channels; }

private:
    struct Bank {
        bool open = false;
        uint64_t row = 0;
        uint64_t act_ready = 0;  // earliest ACT
        uint64_t pre_ready = 0;  // earliest PRE (tRAS after ACT, tWR after write data)
        uint64_t cas_ready = 0;  // earliest CAS (tRCD after ACT)
    };
    struct Rank {
        uint64_t next_refresh = 0;  // when the next refresh is due
        uint64_t busy_until = 0;    // refreshing until
    };
    enum class Field : uint8_t { channel, rank, bank, row, column };

    void refresh_until(Rank& rank, uint32_t rank_index, uint32_t channel, uint64_t cycle);
    Bank& bank_of(const Location& l) {
        return banks_[((static_cast<size_t>(l.channel) * config_.ranks + l.rank) * config_.banks) + l.bank];
    }

    DramConfig config_;
    Cycles cycles_{};
    std::vector<Field> mapping_;  // least significant first
    std::vector<Bank> banks_;
    std::vector<Rank> ranks_;         // channel-major
    // Per channel, the bursts booked on its data bus: start -> end (past ones dropped).
    std::vector<std::map<uint64_t, uint64_t>> bus_slots_;
    // The earliest start >= `earliest` of `length` free cycles on the channel's bus, booked.
    uint64_t reserve_bus(uint32_t channel, uint64_t now, uint64_t earliest, uint64_t length);
    uint64_t refreshes_ = 0;
    uint64_t data_bus_cycles_ = 0;
};

const char* to_string(DramTiming::Row row);

}  // namespace hab::ctl

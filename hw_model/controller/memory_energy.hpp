#pragma once
// Traffic and energy of the pyramid's memories, derived once a run ends from the counters the
// memories keep (docs/controller.md#energy). Nothing here changes timing.
//
// DRAM: the IDD method of Micron's power notes, as DRAMsim3 applies it, per channel and rank,
// summed over the supplies (currents in mA, times in DRAM clocks of tck_ns: mA x V x ns = pJ):
//   activate (ACT with its PRE) = V (IDD0 tRC - (IDD3N tRAS + IDD2N tRP)) tCK,  tRC = tRAS + tRP
//   read burst                  = V (IDD4R - IDD3N) tBURST tCK
//   write burst                 = V (IDD4W - IDD3N) tBURST tCK
//   refresh (all banks)         = V (IDD5 - IDD3N) tRFC tCK
//   background                  = V IDD3N per ns, every channel and rank, the whole frame
// (active standby throughout: an upper bound, as open pages keep rows open). The I/O (VDDQ)
// is not counted. SRAM: pJ per bit read and written, by default Horowitz's 45 nm cache
// figures for the SRAM's size (sram_pj_per_bit).
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/controller/pyramid_memory.hpp"
#include "hw_model/controller/stats.hpp"

namespace hab::ctl {

// Per channel and rank, in pJ (background_mw in mW, i.e. pJ per ns).
struct DramEnergyFigures {
    double activate_pj = 0;
    double read_burst_pj = 0;
    double write_burst_pj = 0;
    double refresh_pj = 0;
    double background_mw = 0;
};
// Throws std::invalid_argument naming memory.dram.power when a figure comes out negative.
DramEnergyFigures dram_energy_figures(const DramConfig& config);

// Horowitz (ISSCC 2014, "Computing's energy problem"), 45 nm: a 64-bit access to an 8 KB cache
// costs 10 pJ, to 32 KB 20 pJ, to 1 MB 100 pJ. Interpolated linearly in log(size) - log(energy)
// between those points and extended beyond them with the nearest segment's slope.
double sram_pj_per_bit(uint64_t bytes);
struct SramEnergyFigures {
    double read_pj_per_bit = 0;
    double write_pj_per_bit = 0;
};
// The configured figures; a figure of 0 takes sram_pj_per_bit(bytes).
SramEnergyFigures sram_energy_figures(const SramConfig& config);
SramEnergyFigures cache_energy_figures(const CacheConfig& config);  // the record cache's, alike

// The statistics scopes the controller wires its memories with: PyramidMemory's counters are
// "memory.<name>", the level store's "sram.<name>" (the figures below read them).
inline constexpr const char* kPyramidMemoryScope = "memory";
inline constexpr const char* kLevelStoreScope = "sram";
inline constexpr const char* kRecordCacheScope = "cache";

// Adds the derived statistics of a run of `cycles` controller cycles: for a DRAM,
// dram.bytes_read / dram.bytes_written, dram.row_hit_rate, dram.bandwidth_utilisation and
// energy_pj.dram.{activate,read,write,refresh,background,total}; for a level store,
// sram.bytes_read / sram.bytes_written and energy_pj.sram.{read,write,total}; with a DRAM,
// with a record cache cache.bytes_read / cache.bytes_written and energy_pj.cache.{read,write,total};
// with a DRAM, energy_pj.total and per client energy_pj.by_client.<client> (its own accesses:
// activates, bursts, SRAM and cache bits; refresh and background belong to no client). `clients` are the memory
// clients' names as the memories registered them.
void add_memory_figures(const MemoryConfig& memory, double clock_mhz, uint64_t cycles, const std::vector<std::string>& clients,
                        StatsRegistry& stats);

}  // namespace hab::ctl

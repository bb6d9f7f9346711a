#include "hw_model/controller/memory_energy.hpp"

#include <cmath>
#include <stdexcept>

#include "hw_model/controller/dram_timing.hpp"

namespace hab::ctl {

DramEnergyFigures dram_energy_figures(const DramConfig& c) {
    DramEnergyFigures e;
    const double trc = static_cast<double>(c.t_ras) + c.t_rp;
    for (const DramSupply& s : c.supplies) {
        e.activate_pj += s.volts * (s.idd0 * trc - (s.idd3n * c.t_ras + s.idd2n * c.t_rp)) * c.tck_ns;
        e.read_burst_pj += s.volts * (s.idd4r - s.idd3n) * c.t_burst * c.tck_ns;
        e.write_burst_pj += s.volts * (s.idd4w - s.idd3n) * c.t_burst * c.tck_ns;
        e.refresh_pj += s.volts * (s.idd5 - s.idd3n) * c.t_rfc * c.tck_ns;
        e.background_mw += s.volts * s.idd3n;
    }
    if (e.activate_pj < 0) {
        throw std::invalid_argument("memory.dram.power: idd0 x tRC is below idd3n x tRAS + idd2n x tRP: an activation "
                                    "would cost negative energy");
    }
    return e;
}

double sram_pj_per_bit(uint64_t bytes) {
    // (log2 bytes, log2 pJ per bit) of Horowitz's three 64-bit accesses.
    static const double points[3][2] = {{13.0, std::log2(10.0 / 64)}, {15.0, std::log2(20.0 / 64)}, {20.0, std::log2(100.0 / 64)}};
    const double x = std::log2(static_cast<double>(std::max<uint64_t>(bytes, 1)));
    const int segment = x < points[1][0] ? 0 : 1;
    const double* a = points[segment];
    const double* b = points[segment + 1];
    return std::exp2(a[1] + (x - a[0]) * (b[1] - a[1]) / (b[0] - a[0]));
}

SramEnergyFigures sram_energy_figures(const SramConfig& c) {
    const double derived = sram_pj_per_bit(c.bytes);
    return {c.read_pj_per_bit > 0 ? c.read_pj_per_bit : derived, c.write_pj_per_bit > 0 ? c.write_pj_per_bit : derived};
}

SramEnergyFigures cache_energy_figures(const CacheConfig& c) {
    const double derived = sram_pj_per_bit(c.bytes);
    return {c.read_pj_per_bit > 0 ? c.read_pj_per_bit : derived, c.write_pj_per_bit > 0 ? c.write_pj_per_bit : derived};
}

void add_memory_figures(const MemoryConfig& memory, double clock_mhz, uint64_t cycles, const std::vector<std::string>& clients,
                        StatsRegistry& stats) {
    const auto get = [&](const std::string& name) { return static_cast<double>(stats.get(name)); };
    const std::string m = std::string(kPyramidMemoryScope) + ".", s = std::string(kLevelStoreScope) + ".";
    std::vector<double> by_client(clients.size(), 0.0);
    double sram_total = 0;
    const bool sram = memory.sram.bytes > 0;
    if (sram) {
        stats.add_counter(s + "bytes_read") = stats.get(s + "read_bytes");
        stats.add_counter(s + "bytes_written") = stats.get(s + "write_bytes");
        const SramEnergyFigures f = sram_energy_figures(memory.sram);
        const double read = 8 * get(s + "read_bytes") * f.read_pj_per_bit;
        const double write = 8 * get(s + "write_bytes") * f.write_pj_per_bit;
        sram_total = read + write;
        stats.add_figure("energy_pj.sram.read", read);
        stats.add_figure("energy_pj.sram.write", write);
        stats.add_figure("energy_pj.sram.total", sram_total);
        for (size_t c = 0; c < clients.size(); ++c) {
            by_client[c] += 8 * (get(s + clients[c] + ".read_bytes") * f.read_pj_per_bit +
                                 get(s + clients[c] + ".write_bytes") * f.write_pj_per_bit);
        }
    }
    if (memory.cache.bytes > 0) {
        const std::string k = std::string(kRecordCacheScope) + ".";
        stats.add_counter(k + "bytes_read") = stats.get(k + "read_bytes");
        stats.add_counter(k + "bytes_written") = stats.get(k + "write_bytes");
        const SramEnergyFigures f = cache_energy_figures(memory.cache);
        const double read = 8 * get(k + "read_bytes") * f.read_pj_per_bit;
        const double write = 8 * get(k + "write_bytes") * f.write_pj_per_bit;
        sram_total += read + write;
        stats.add_figure("energy_pj.cache.read", read);
        stats.add_figure("energy_pj.cache.write", write);
        stats.add_figure("energy_pj.cache.total", read + write);
        for (size_t c = 0; c < clients.size(); ++c) {
            by_client[c] += 8 * (get(k + clients[c] + ".read_bytes") * f.read_pj_per_bit +
                                 get(k + clients[c] + ".write_bytes") * f.write_pj_per_bit);
        }
    }
    if (memory.kind != "dram") return;
    const DramConfig& d = memory.dram;
    const DramTiming timing(d, clock_mhz);
    stats.add_counter("dram.bytes_read") = stats.get(m + "read_bytes");
    stats.add_counter("dram.bytes_written") = stats.get(m + "write_bytes");
    const double accesses = get(m + "dram.row_hits") + get(m + "dram.row_misses") + get(m + "dram.row_conflicts");
    stats.add_figure("dram.row_hit_rate", accesses > 0 ? get(m + "dram.row_hits") / accesses : 0.0);
    const double channel_cycles = static_cast<double>(d.channels) * static_cast<double>(cycles);
    stats.add_figure("dram.bandwidth_utilisation", channel_cycles > 0 ? get(m + "bus_busy_cycles") / channel_cycles : 0.0);
    // Every rank refreshes every tREFI, traffic or not: the refreshes due within the frame.
    const uint64_t refreshes = uint64_t{d.channels} * d.ranks * (cycles / timing.cycles().refi);
    stats.add_counter("dram.refreshes_due") = refreshes;
    const DramEnergyFigures f = dram_energy_figures(d);
    const double activate = (get(m + "dram.row_misses") + get(m + "dram.row_conflicts")) * f.activate_pj;
    const double read = get(m + "dram.read_bursts") * f.read_burst_pj;
    const double write = get(m + "dram.write_bursts") * f.write_burst_pj;
    const double refresh = static_cast<double>(refreshes) * f.refresh_pj;
    const double background =
        f.background_mw * d.channels * d.ranks * static_cast<double>(cycles) * (1000.0 / clock_mhz);  // mW x ns = pJ
    const double dram_total = activate + read + write + refresh + background;
    stats.add_figure("energy_pj.dram.activate", activate);
    stats.add_figure("energy_pj.dram.read", read);
    stats.add_figure("energy_pj.dram.write", write);
    stats.add_figure("energy_pj.dram.refresh", refresh);
    stats.add_figure("energy_pj.dram.background", background);
    stats.add_figure("energy_pj.dram.total", dram_total);
    stats.add_figure("energy_pj.total", dram_total + sram_total);
    for (size_t c = 0; c < clients.size(); ++c) {
        const std::string prefix = m + "dram." + clients[c] + ".";
        by_client[c] += get(prefix + "activates") * f.activate_pj + get(prefix + "read_bursts") * f.read_burst_pj +
                        get(prefix + "write_bursts") * f.write_burst_pj;
        stats.add_figure("energy_pj.by_client." + clients[c], by_client[c]);
    }
}

}  // namespace hab::ctl

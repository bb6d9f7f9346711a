#pragma once
// Opt-in traces of a Simulator, limited to a cycle window [first, last]: a VCD file (GTKWave)
// with every unit's state (a 2-bit wire: 0 idle, 1 busy, 2 stalled) and every link's
// occupancy (a 32-bit register), and a Chrome trace JSON (Perfetto, chrome://tracing) with
// a span per unit state and a counter per link. One VCD time unit is one cycle
// ("$timescale 1 ns": exact at the default 1000 MHz). Only changes are written.
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "hw_model/controller/simulator.hpp"

namespace hab::ctl {

struct TraceWindow {
    uint64_t first = 0;
    uint64_t last = 100000;
};
// "A:B" with A <= B; throws std::invalid_argument.
TraceWindow parse_trace_window(const std::string& text);

class Tracer {
public:
    // Either path may be empty (no such trace). Files are written to "<path>.tmp-<pid>" and
    // renamed by finish(). clock_mhz sets the Chrome trace's microseconds.
    Tracer(const Simulator& sim, TraceWindow window, std::string vcd_path, std::string chrome_path, double clock_mhz);
    ~Tracer();
    Tracer(const Tracer&) = delete;
    Tracer& operator=(const Tracer&) = delete;

    // Samples the state after `cycle` (hook it into Simulator::on_cycle_end).
    void sample(uint64_t cycle);
    // Closes open spans, writes the ends of the files and renames them into place.
    void finish();

private:
    void write_vcd_header();
    double micros(uint64_t cycle) const { return static_cast<double>(cycle) / clock_mhz_; }
    void end_span(size_t unit, uint64_t end_cycle);

    const Simulator& sim_;
    TraceWindow window_;
    std::string vcd_path_, chrome_path_;
    std::string vcd_tmp_, chrome_tmp_;
    double clock_mhz_;
    std::ofstream vcd_, chrome_;
    bool first_event_ = true;
    bool started_ = false;
    bool finished_ = false;
    std::vector<int> unit_state_;
    std::vector<uint64_t> span_start_;
    std::vector<int64_t> link_occupancy_;
    std::vector<std::string> unit_ids_, link_ids_;
};

}  // namespace hab::ctl

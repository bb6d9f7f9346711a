// The DRAM timing model against the formulas of its timing parameters (the way DRAMsim3 tests
// its own): each case states the expected cycle as a sum of parameters, never a number.
#include <catch2/catch.hpp>

#include "hw_model/controller/dram_timing.hpp"

using namespace hab::ctl;

namespace {

// The controller at the DRAM's own clock: one cycle per DRAM clock.
DramTiming at_dram_clock(const DramConfig& c) { return DramTiming(c, 1000.0 / c.tck_ns); }

// The address of (channel, bank, row, column) under the default mapping ro-ra-ba-co-ch.
uint64_t address_of(const DramConfig& c, uint64_t channel, uint64_t bank, uint64_t row, uint64_t column = 0) {
    const uint64_t columns = c.row_bytes / c.burst_bytes;
    return ((((row * c.ranks + 0) * c.banks + bank) * columns + column) * c.channels + channel) * c.burst_bytes;
}

}  // namespace

TEST_CASE("DRAM: a row miss, a row hit and a row conflict cost what their commands add up to", "[dram]") {
    for (const char* preset : {"lpddr4-3200", "hbm2"}) {
        INFO(preset);
        const DramConfig c = dram_preset(preset);
        DramTiming d = at_dram_clock(c);
        const auto& t = d.cycles();
        REQUIRE(t.cl == c.t_cl);  // one cycle per DRAM clock
        const uint64_t a0 = address_of(c, 0, 0, 5);
        // A closed bank: ACT, tRCD, CAS, tCL, one burst.
        const auto miss = d.access(100, a0, c.burst_bytes, false);
        CHECK(miss.row == DramTiming::Row::miss);
        CHECK(miss.done == 100 + t.rcd + t.cl + t.burst);
        // The same row, long after: CAS, tCL, one burst.
        const uint64_t later = 100 + 10 * t.ras;
        const auto hit = d.access(later, address_of(c, 0, 0, 5, 1), c.burst_bytes, false);
        CHECK(hit.row == DramTiming::Row::hit);
        CHECK(hit.done == later + t.cl + t.burst);
        // Another row of that bank, long after its ACT: PRE, tRP, ACT, tRCD, CAS, tCL, burst.
        const uint64_t later2 = later + 10 * t.ras;
        const auto conflict = d.access(later2, address_of(c, 0, 0, 6), c.burst_bytes, false);
        CHECK(conflict.row == DramTiming::Row::conflict);
        CHECK(conflict.done == later2 + t.rp + t.rcd + t.cl + t.burst);
    }
}

TEST_CASE("DRAM: back-to-back row hits stream at the data bus rate, one burst per tBURST", "[dram]") {
    const DramConfig c = dram_preset("lpddr4-3200");
    DramTiming d = at_dram_clock(c);
    const auto& t = d.cycles();
    d.access(0, address_of(c, 0, 0, 1), c.burst_bytes, false);  // opens the row
    const uint64_t t0 = 10 * t.ras;
    for (uint64_t k = 0; k < 8; ++k) {
        const auto a = d.access(t0 + k, address_of(c, 0, 0, 1, k), c.burst_bytes, false);
        CHECK(a.row == DramTiming::Row::hit);
        CHECK(a.done == t0 + t.cl + (k + 1) * t.burst);  // the bus, not the latency, sets the pace
    }
    CHECK(d.data_bus_cycles() == 9 * t.burst);
    // Another channel has its own bus: not delayed by those.
    const auto other = d.access(t0 + 8, address_of(c, 1, 0, 1), c.burst_bytes, false);
    CHECK(other.done == t0 + 8 + t.rcd + t.cl + t.burst);
}

TEST_CASE("DRAM: tRAS, tWR and the write latency hold a precharge back", "[dram]") {
    const DramConfig c = dram_preset("hbm2");
    DramTiming d = at_dram_clock(c);
    const auto& t = d.cycles();
    // A conflict right after the row's ACT waits for tRAS before its PRE.
    d.access(0, address_of(c, 0, 3, 1), c.burst_bytes, false);  // ACT at 0
    const auto soon = d.access(1, address_of(c, 0, 3, 2), c.burst_bytes, false);
    CHECK(soon.done == t.ras + t.rp + t.rcd + t.cl + t.burst);
    // A write: data tCWL after its CAS; the next PRE tWR after the write data.
    const uint64_t w0 = 100 * t.ras;
    const auto write = d.access(w0, address_of(c, 0, 5, 1), c.burst_bytes, true);
    CHECK(write.done == w0 + t.rcd + t.cwl + t.burst);
    const auto after = d.access(write.done, address_of(c, 0, 5, 2), c.burst_bytes, false);
    const uint64_t pre = std::max(w0 + t.ras, write.done + t.wr);
    CHECK(after.done == pre + t.rp + t.rcd + t.cl + t.burst);
}

TEST_CASE("DRAM: a refresh closes every row and holds the rank for tRFC", "[dram]") {
    const DramConfig c = dram_preset("lpddr4-3200");
    DramTiming d = at_dram_clock(c);
    const auto& t = d.cycles();
    d.access(0, address_of(c, 0, 2, 7), c.burst_bytes, false);  // row 7 open
    const auto a = d.access(t.refi, address_of(c, 0, 2, 7), c.burst_bytes, false);
    CHECK(d.refreshes() == 1);
    CHECK(a.refresh_wait);
    CHECK(a.row == DramTiming::Row::miss);  // the refresh closed it
    CHECK(a.done == t.refi + t.rfc + t.rcd + t.cl + t.burst);
    // Refreshes are per rank: long idle stretches count every one that fell due.
    d.access(10 * t.refi + 1, address_of(c, 0, 0, 0), c.burst_bytes, false);
    CHECK(d.refreshes() == 10);
}

TEST_CASE("DRAM: a request of several bursts holds the bus for each, and the mapping is the parameter", "[dram]") {
    DramConfig c = dram_preset("hbm2");
    {
        DramTiming d = at_dram_clock(c);
        const auto& t = d.cycles();
        const auto a = d.access(0, address_of(c, 0, 0, 0), 3 * c.burst_bytes, false);
        CHECK(a.bursts == 3);
        CHECK(a.done == t.rcd + t.cl + 3 * t.burst);
        // An unaligned request touches one more burst.
        CHECK(d.access(10 * t.ras, address_of(c, 0, 0, 0) + 8, c.burst_bytes, false).bursts == 2);
        // ro-ra-ba-co-ch: consecutive bursts go to consecutive channels.
        for (uint32_t k = 0; k < c.channels; ++k) CHECK(d.locate(uint64_t{k} * c.burst_bytes).channel == k);
    }
    c.address_mapping = "ch-ra-ro-ba-co";  // consecutive bursts along a row, then the next bank
    DramTiming d = at_dram_clock(c);
    const uint64_t columns = c.row_bytes / c.burst_bytes;
    CHECK(d.locate(0).column == 0);
    CHECK(d.locate((columns - 1) * c.burst_bytes).column == columns - 1);
    CHECK(d.locate(columns * c.burst_bytes).bank == 1);
    CHECK(d.locate(columns * c.burst_bytes).channel == 0);
}

TEST_CASE("DRAM: parameters in DRAM clocks become whole controller cycles, rounded up", "[dram]") {
    const DramConfig c = dram_preset("lpddr4-3200");  // tCK 0.625 ns
    const DramTiming d(c, 1000.0);                    // a 1 ns controller cycle
    CHECK(d.cycles().cl == 20);                       // 32 x 0.625 = 20 ns
    CHECK(d.cycles().rcd == 19);                      // 29 x 0.625 = 18.125 ns
    CHECK(d.cycles().burst == 5);                     // 8 x 0.625 = 5 ns
    CHECK(d.cycles().refi == 3905);                   // 6247 x 0.625 = 3904.375 ns
}

TEST_CASE("DRAM: a configuration that cannot work is refused naming its key", "[dram]") {
    DramConfig c = dram_preset("hbm2");
    c.banks = 12;
    CHECK_THROWS_WITH(check_dram_config(c), Catch::Contains("memory.dram.banks"));
    c = dram_preset("hbm2");
    c.address_mapping = "ro-ba-co-ch";
    CHECK_THROWS_WITH(check_dram_config(c), Catch::Contains("address_mapping") && Catch::Contains("ro-ba-co-ch"));
    c = dram_preset("hbm2");
    c.t_rfc = c.t_refi;
    CHECK_THROWS_WITH(check_dram_config(c), Catch::Contains("t_refi"));
    CHECK_THROWS_WITH(dram_preset("ddr9"), Catch::Contains("lpddr4-3200, hbm2"));
}

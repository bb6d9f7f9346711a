// Traffic and energy of the pyramid's memories (hw_model/controller/memory_energy.hpp): the
// energy figures from the IDD formulas on the cited datasheet currents, Horowitz's SRAM points,
// and a frame's energy as the sum of its counted accesses times the figures.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "hw_model/controller/config.hpp"
#include "hw_model/controller/controller.hpp"
#include "hw_model/controller/memory_energy.hpp"
#include "raster/analytic_scenes.hpp"

using namespace hab;
using namespace hab::ctl;

TEST_CASE("DRAM energy figures are the IDD method's formulas on the presets' currents", "[controller][energy][dram]") {
    // LPDDR4-3200 (tCK 0.625 ns; tRAS 68, tRP 27, tBURST 8, tRFC 288 clocks), Micron's 6 Gb
    // part: VDD1 1.8 V and VDD2 1.1 V; IDD0 3.5 / 45, IDD2N 2.0 / 27, IDD3N 2.25 / 30,
    // IDD4R 2.25 / 275, IDD4W 2.25 / 210, IDD5 10 / 90 mA.
    const DramEnergyFigures lp = dram_energy_figures(dram_preset("lpddr4-3200"));
    CHECK(lp.activate_pj == Approx((1.8 * (3.5 * 95 - (2.25 * 68 + 2.0 * 27)) + 1.1 * (45 * 95 - (30 * 68 + 27 * 27))) * 0.625));
    CHECK(lp.read_burst_pj == Approx(1.1 * (275 - 30) * 8 * 0.625));
    CHECK(lp.write_burst_pj == Approx(1.1 * (210 - 30) * 8 * 0.625));
    CHECK(lp.refresh_pj == Approx((1.8 * (10 - 2.25) + 1.1 * (90 - 30)) * 288 * 0.625));
    CHECK(lp.background_mw == Approx(1.8 * 2.25 + 1.1 * 30));
    // A 32-byte read burst: about 5.3 pJ a bit.
    CHECK(lp.read_burst_pj / (32 * 8) == Approx(5.26).epsilon(0.01));
    // HBM2 (tCK 1 ns; tRAS 34, tRP 14, tBURST 2, tRFC 260), DRAMsim3's figures: VDD 1.2 V,
    // IDD0 65, IDD2N 40, IDD3N 55, IDD4R 390, IDD4W 500, IDD5 250 mA.
    const DramEnergyFigures hbm = dram_energy_figures(dram_preset("hbm2"));
    CHECK(hbm.activate_pj == Approx(1.2 * (65 * 48 - (55 * 34 + 40 * 14))));
    CHECK(hbm.read_burst_pj == Approx(1.2 * (390 - 55) * 2));
    CHECK(hbm.write_burst_pj == Approx(1.2 * (500 - 55) * 2));
    CHECK(hbm.refresh_pj == Approx(1.2 * (250 - 55) * 260));
    CHECK(hbm.background_mw == Approx(1.2 * 55));
    // A bit read costs less on HBM2 than on LPDDR4, as the parts' classes say.
    CHECK(hbm.read_burst_pj / (64 * 8) < lp.read_burst_pj / (32 * 8));
}

TEST_CASE("SRAM energy per bit follows Horowitz's three points between and beyond them", "[controller][energy][sram]") {
    CHECK(sram_pj_per_bit(8 << 10) == Approx(10.0 / 64));
    CHECK(sram_pj_per_bit(32 << 10) == Approx(20.0 / 64));
    CHECK(sram_pj_per_bit(1 << 20) == Approx(100.0 / 64));
    CHECK(sram_pj_per_bit(256 << 10) == Approx(20.0 / 64 * std::pow(5.0, 0.6)));  // 3 of the 5 octaves to 1 MB
    CHECK(sram_pj_per_bit(4 << 20) == Approx(100.0 / 64 * std::pow(5.0, 0.4)));   // the last segment's slope, 2 octaves on
    CHECK(sram_pj_per_bit(2 << 10) == Approx(10.0 / 64 / 2));                     // the first segment's: x2 energy per x4 size
    SramConfig given;
    given.bytes = 64 << 10;
    given.write_pj_per_bit = 0.7;
    const SramEnergyFigures f = sram_energy_figures(given);
    CHECK(f.read_pj_per_bit == Approx(sram_pj_per_bit(64 << 10)));
    CHECK(f.write_pj_per_bit == 0.7);
}

TEST_CASE("a frame's energy is the sum of its counted accesses times the figures", "[controller][energy]") {
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 1, find_analytic_scene("softshadow").info.sample_dimensions));
    const Lattice lattice(45, 31, 3);
    HierarchicalParams p;
    p.levels = 3;
    p.spp = 5.0;
    p.n_fail = 5;
    for (const char* preset : {"lpddr4-3200", "hbm2"}) {
        ControllerConfig config;
        config.memory.kind = "dram";
        config.memory.dram = dram_preset(preset);
        config.memory.sram.bytes = 16 << 10;
        Controller controller(*renderer, lattice, p, config);
        const ControllerResult r = controller.run();
        const nlohmann::json& s = r.stats;
        const auto n = [&](const std::string& key) { return s.at(key).get<double>(); };
        const DramEnergyFigures d = dram_energy_figures(config.memory.dram);
        const SramEnergyFigures e = sram_energy_figures(config.memory.sram);
        INFO(preset);
        CHECK(n("energy_pj.dram.activate") == Approx((n("memory.dram.row_misses") + n("memory.dram.row_conflicts")) * d.activate_pj));
        CHECK(n("energy_pj.dram.read") == Approx(n("memory.dram.read_bursts") * d.read_burst_pj));
        CHECK(n("energy_pj.dram.write") == Approx(n("memory.dram.write_bursts") * d.write_burst_pj));
        const DramTiming timing(config.memory.dram, config.clock_mhz);
        const double ranks = static_cast<double>(config.memory.dram.channels * config.memory.dram.ranks);
        CHECK(n("dram.refreshes_due") == ranks * static_cast<double>(r.cycles / timing.cycles().refi));
        CHECK(n("energy_pj.dram.refresh") == Approx(n("dram.refreshes_due") * d.refresh_pj));
        CHECK(n("energy_pj.dram.background") == Approx(ranks * d.background_mw * static_cast<double>(r.cycles)));  // 1 ns cycles
        CHECK(n("energy_pj.dram.total") == Approx(n("energy_pj.dram.activate") + n("energy_pj.dram.read") + n("energy_pj.dram.write") +
                                                  n("energy_pj.dram.refresh") + n("energy_pj.dram.background")));
        CHECK(n("energy_pj.sram.total") ==
              Approx(8 * (n("sram.read_bytes") * e.read_pj_per_bit + n("sram.write_bytes") * e.write_pj_per_bit)));
        CHECK(n("energy_pj.total") == Approx(n("energy_pj.dram.total") + n("energy_pj.sram.total")));
        CHECK(n("sram.bytes_read") > 0);
        CHECK(n("dram.bytes_read") == n("memory.read_bytes"));
        CHECK(n("dram.bytes_written") == n("memory.write_bytes"));
        // The clients' shares add up to every access's energy (refresh and background are no
        // client's), and their bytes and bursts to the memories' totals.
        double clients = 0, bytes = 0, sram_bytes = 0, bursts = 0, activates = 0;
        for (const char* c : {"accumulator", "refiner", "scan_out"}) {
            clients += n(std::string("energy_pj.by_client.") + c);
            bytes += n(std::string("memory.") + c + ".read_bytes") + n(std::string("memory.") + c + ".write_bytes");
            sram_bytes += n(std::string("sram.") + c + ".read_bytes") + n(std::string("sram.") + c + ".write_bytes");
            bursts += n(std::string("memory.dram.") + c + ".read_bursts") + n(std::string("memory.dram.") + c + ".write_bursts");
            activates += n(std::string("memory.dram.") + c + ".activates");
        }
        CHECK(clients == Approx(n("energy_pj.dram.activate") + n("energy_pj.dram.read") + n("energy_pj.dram.write") +
                                n("energy_pj.sram.total")));
        CHECK(bytes == n("memory.read_bytes") + n("memory.write_bytes"));
        CHECK(sram_bytes == n("sram.read_bytes") + n("sram.write_bytes"));
        CHECK(bursts == n("memory.dram.read_bursts") + n("memory.dram.write_bursts"));
        CHECK(activates == n("memory.dram.row_misses") + n("memory.dram.row_conflicts"));
        CHECK(n("dram.row_hit_rate") == Approx(n("memory.dram.row_hits") / (n("memory.dram.row_hits") + activates)));
        CHECK(n("dram.bandwidth_utilisation") == Approx(n("memory.bus_busy_cycles") / (config.memory.dram.channels * static_cast<double>(r.cycles))));
    }
    // The flat memory has no energy model: no energy figures, and none made up.
    ControllerConfig flat;
    Controller controller(*renderer, lattice, p, flat);
    const ControllerResult r = controller.run();
    CHECK(!r.stats.contains("energy_pj.total"));
    CHECK(!r.stats.contains("dram.bytes_read"));
}

TEST_CASE("DRAM currents and SRAM figures are configured, resolved and refused by key", "[controller][energy][config]") {
    const ControllerConfig c = config_from_json(
        nlohmann::json::parse(R"({"memory": {"kind": "dram", "dram": {"preset": "hbm2", "power": {"idd4r": [400]}},
                                             "sram": {"bytes": 65536, "read_pj_per_bit": 0.5}}})"),
        "e.json");
    CHECK(c.memory.dram.supplies.size() == 1);
    CHECK(c.memory.dram.supplies[0].idd4r == 400);
    CHECK(c.memory.dram.supplies[0].idd0 == 65);  // the preset's
    const nlohmann::json resolved = to_json(c);
    CHECK(resolved["memory"]["dram"]["power"]["idd4r"] == nlohmann::json::array({400.0}));
    CHECK(resolved["memory"]["sram"]["read_pj_per_bit"] == 0.5);
    CHECK(resolved["memory"]["sram"]["write_pj_per_bit"] == Approx(sram_pj_per_bit(65536)));  // resolved: the figure used
    CHECK(config_from_json(resolved, "again.json").memory.dram.supplies[0].idd4r == 400);
    const auto refused = [](const char* text) { return config_from_json(nlohmann::json::parse(text), "bad.json"); };
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"power": {"idd4r": [400]}}}})"),
                      Catch::Contains("memory.dram.power.idd4r") && Catch::Contains("1 entries for 2 supplies"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"power": {"vdd": [1.2, 1.1, 1.0]}}}})"),
                      Catch::Contains("memory.dram.power.idd0") && Catch::Contains("must be given"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"power": {"idd2n": [2, "x"]}}}})"),
                      Catch::Contains("memory.dram.power.idd2n") && Catch::Contains("array of numbers"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"power": {"idd3n": [1, 1]}}}})"),
                      Catch::Contains("memory.dram.power"));  // below idd2n
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"power": {"idd": [1]}}}})"),
                      Catch::Contains("memory.dram.power.idd: unknown key"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"sram": {"bytes": 4096, "read_pj_per_bit": -1}}})"),
                      Catch::Contains("memory.sram.read_pj_per_bit"));
}

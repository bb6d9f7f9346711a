// The controller's word formats, configuration, failsafe tile culling and unit-level
// behaviour inside the full model (back-pressure, the depth criterion, statistics).
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <algorithm>
#include <limits>
#include <optional>
#include <set>
#include <vector>
#include <string>

#include "hw_model/controller/config.hpp"
#include "hw_model/controller/controller.hpp"
#include "hw_model/controller/failsafe_requester.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/word_format.hpp"
#include "hw_model/golden_model.hpp"
#include "raster/analytic_scenes.hpp"
#include "tests/support.hpp"

using namespace hab;
using namespace hab::ctl;
using hab::test::grey;
using hab::test::integrand_renderer;

namespace {

float q(const WordFormat& f, double v) {
    bool saturated = false;
    return f.quantize(v, saturated);
}
bool saturates(const WordFormat& f, double v) {
    bool saturated = false;
    f.quantize(v, saturated);
    return saturated;
}

HierarchicalParams params(int levels, double spp, int n_fail) {
    HierarchicalParams p;
    p.levels = levels;
    p.spp = spp;
    p.n_fail = n_fail;
    return p;
}

std::unique_ptr<Renderer> softshadow() {
    return make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 1, find_analytic_scene("softshadow").info.sample_dimensions));
}

}  // namespace

TEST_CASE("word formats round to nearest even and saturate", "[controller][format]") {
    const WordFormat fp16 = WordFormat::fp16(), bf16 = WordFormat::bf16(), fp32 = WordFormat::fp32();
    CHECK(q(fp32, 1.0 / 3.0) == static_cast<float>(1.0 / 3.0));
    CHECK(q(fp16, 1.0 / 3.0) == 0.333251953125f);  // 0x3555
    CHECK(q(bf16, 1.0 / 3.0) == 0.333984375f);     // 0x3eab
    CHECK(q(fp16, 1.0 + std::ldexp(1.0, -11)) == 1.0f);  // a tie: to even
    CHECK(q(fp16, 1.0 + 3 * std::ldexp(1.0, -11)) == static_cast<float>(1.0 + std::ldexp(1.0, -9)));
    CHECK(q(fp16, std::ldexp(1.0, -24)) == static_cast<float>(std::ldexp(1.0, -24)));  // smallest subnormal
    CHECK(q(fp16, 65504.0) == 65504.0f);
    CHECK(!saturates(fp16, 65504.0));
    CHECK(saturates(fp16, 65520.0));  // rounds to 65536: beyond the largest finite
    CHECK(q(fp16, 1e6) == 65504.0f);
    CHECK(saturates(fp32, 1e39));
    CHECK(q(fp32, 1e39) == std::numeric_limits<float>::max());
    const WordFormat fixed = WordFormat::fixed(2, 4);
    CHECK(fixed.bytes() == 1);
    CHECK(fixed.max_value() == 3.9375);
    CHECK(q(fixed, 1.0 / 3.0) == 0.3125f);  // 5/16
    CHECK(q(fixed, 10.0) == 3.9375f);
    CHECK(saturates(fixed, 10.0));
    CHECK(q(fixed, -10.0) == -4.0f);
    CHECK(saturates(fixed, -10.0));
    CHECK(WordFormat::fixed(8, 16).bytes() == 4);
    CHECK(WordFormat::fixed(7, 8).bytes() == 2);
    CHECK_THROWS_WITH(WordFormat::fixed(20, 8), Catch::Contains("<= 24"));
    CHECK(fp16.name() == "fp16");
    CHECK(WordFormat::fixed(3, 5).name() == "fixed3.5");
}

TEST_CASE("sums in a narrow fixed-point word saturate and are counted", "[controller][format]") {
    auto renderer = integrand_renderer([](const SampleContext&) { return grey(1.0); });
    const Lattice lattice(17, 17, 2);
    ControllerConfig config;
    config.word_format = WordFormat::fixed(3, 4);  // at most 7.9375: sums of 16 ones saturate
    Controller controller(*renderer, lattice, params(2, 16.0, 16), config);
    const ControllerResult result = controller.run();
    CHECK(result.stats.at("accumulator.saturated_words").get<uint64_t>() > 0);
    // means of saturated sums: 7.9375 / count < 1 in every channel
    CHECK(result.reconstruction.padded.at(0, 0)[0] < 1.0f);
}

TEST_CASE("fp16 and bfloat16 pyramids stay close to the fp32 golden model", "[controller][format]") {
    auto renderer = softshadow();
    const Lattice lattice(40, 23, 3);
    const HierarchicalParams p = params(3, 4.0, 4);
    const Reconstruction golden = reconstruct_hierarchical<float>(*renderer, lattice, p);
    for (const WordFormat& format : {WordFormat::fp16(), WordFormat::bf16(), WordFormat::fixed(6, 12)}) {
        ControllerConfig config;
        config.word_format = format;
        Controller controller(*renderer, lattice, p, config);
        const ControllerResult result = controller.run();
        const double error = rmse(result.reconstruction.cropped(), golden.cropped());
        INFO(format.name() << ": RMSE vs fp32 " << error);
        CHECK(error < (format.kind == WordKind::bf16 ? 0.05 : 0.01));
        CHECK(result.stats.at("accumulator.saturated_words").get<uint64_t>() == 0);
    }
}

TEST_CASE("configuration keys: defaults, unknown keys and ranges are errors naming key and file", "[controller][config]") {
    const ControllerConfig defaults = config_from_json(nlohmann::json::object(), "empty.json");
    CHECK(to_json(defaults) == to_json(ControllerConfig{}));
    const nlohmann::json full = to_json(ControllerConfig{});
    CHECK(to_json(config_from_json(full, "full.json")) == full);  // every key reads back
    CHECK(config_hash(full) == config_hash(to_json(ControllerConfig{})));
    nlohmann::json other = full;
    other["memory"]["latency_cycles"] = 21;
    CHECK(config_hash(other) != config_hash(full));
    CHECK(config_hash(full).size() == 16);

    CHECK_THROWS_WITH(config_from_json({{"memory", {{"latency", 3}}}}, "hw.json"),
                      Catch::Contains("hw.json: memory.latency: unknown key"));
    CHECK_THROWS_WITH(config_from_json({{"clock", 3}}, "hw.json"), Catch::Contains("hw.json: clock: unknown key"));
    CHECK_THROWS_WITH(config_from_json({{"memory", {{"latency_cycles", 0}}}}, "hw.json"),
                      Catch::Contains("hw.json: memory.latency_cycles: must be in [1,"));
    CHECK_THROWS_WITH(config_from_json({{"memory", {{"banks", -2}}}}, "hw.json"), Catch::Contains("memory.banks"));
    CHECK_THROWS_WITH(config_from_json({{"memory", {{"banks", 2.5}}}}, "hw.json"), Catch::Contains("memory.banks: must be a whole number"));
    CHECK_THROWS_WITH(config_from_json({{"links", {{"fragments", {{"capacity", 0}}}}}}, "hw.json"),
                      Catch::Contains("hw.json: links.fragments.capacity"));
    CHECK_THROWS_WITH(config_from_json({{"word_format", {{"type", "fp8"}}}}, "hw.json"), Catch::Contains("word_format.type"));
    CHECK_THROWS_WITH(config_from_json({{"word_format", {{"type", "fixed"}, {"integer_bits", 20}, {"fraction_bits", 20}}}}, "hw.json"),
                      Catch::Contains("word_format.integer_bits"));
    CHECK_THROWS_WITH(config_from_json({{"scan_out", {{"enabled", 1}}}}, "hw.json"), Catch::Contains("scan_out.enabled: must be true or false"));
    CHECK_THROWS_WITH(config_from_json({{"refiner", {{"depth_criterion", true}}}}, "hw.json"),
                      Catch::Contains("refiner.depth_criterion"));
    const ControllerConfig fixed = config_from_json({{"word_format", {{"type", "fixed"}, {"integer_bits", 6}, {"fraction_bits", 10}}}}, "f.json");
    CHECK(fixed.word_format == WordFormat::fixed(6, 10));
}

TEST_CASE("a DRAM memory is configured from a preset and its overrides, and bad keys are named", "[controller][config][dram]") {
    const ControllerConfig hbm = config_from_json(
        nlohmann::json::parse(R"({"memory": {"kind": "dram", "dram": {"preset": "hbm2", "queue_depth": 9, "t_cl": 15}}})"), "d.json");
    CHECK(hbm.memory.kind == "dram");
    CHECK(hbm.memory.dram.channels == dram_preset("hbm2").channels);
    CHECK(hbm.memory.dram.queue_depth == 9);
    CHECK(hbm.memory.dram.t_cl == 15);
    const nlohmann::json resolved = to_json(hbm);
    CHECK(resolved["memory"]["kind"] == "dram");
    CHECK(resolved["memory"]["dram"]["t_cl"] == 15);
    CHECK(config_from_json(resolved, "again.json").memory.dram.t_cl == 15);  // the resolved configuration reads back
    CHECK(config_hash(resolved) != config_hash(to_json(ControllerConfig{})));
    CHECK(!to_json(ControllerConfig{})["memory"].contains("kind"));  // the flat memory's configuration is as it was
    const auto refused = [](const char* text) { return config_from_json(nlohmann::json::parse(text), "bad.json"); };
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "sram"}})"), Catch::Contains("bad.json: memory.kind") && Catch::Contains("flat, dram"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"dram": {}}})"), Catch::Contains("memory.dram") && Catch::Contains("kind"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"preset": "ddr9"}}})"), Catch::Contains("memory.dram.preset"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"tRCD": 3}}})"), Catch::Contains("memory.dram.tRCD: unknown key"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"kind": "dram", "dram": {"banks": 6}}})"), Catch::Contains("memory.dram.banks"));
    CHECK_THROWS_WITH(refused(R"({"memory": {"sram": {"bytes": 4096, "policy": "lru"}}})"),
                      Catch::Contains("memory.sram.policy") && Catch::Contains("coarsest-first, fill"));
    const ControllerConfig sram = config_from_json(nlohmann::json::parse(R"({"memory": {"sram": {"bytes": 4096, "ports": 4}}})"), "s.json");
    CHECK(to_json(sram)["memory"]["sram"]["ports"] == 4);
    CHECK(config_from_json(to_json(sram), "again.json").memory.sram.bytes == 4096);
    CHECK(!to_json(ControllerConfig{})["memory"].contains("sram"));
}

TEST_CASE("the level store takes exactly the coarse levels' traffic off the pyramid memory", "[controller][sram]") {
    auto renderer = softshadow();
    const Lattice lattice(45, 31, 3);
    const HierarchicalParams p = params(3, 5.0, 5);
    ControllerConfig flat;
    flat.scan_out.enabled = false;  // no free-running reads: the traffic is the same in every configuration
    ControllerConfig with_sram = flat;
    with_sram.memory.sram.bytes = 1 << 20;  // every level
    Controller plain(*renderer, lattice, p, flat);
    const ControllerResult a = plain.run();
    Controller stored(*renderer, lattice, p, with_sram);
    const ControllerResult b = stored.run();
    CHECK(b.reconstruction.padded == a.reconstruction.padded);  // timing only
    const auto stat = [](const ControllerResult& r, const char* key) { return r.stats.at(key).get<uint64_t>(); };
    CHECK(stat(b, "sram.reads") + stat(b, "memory.reads") == stat(a, "memory.reads"));
    CHECK(stat(b, "sram.writes") + stat(b, "memory.writes") == stat(a, "memory.writes"));
    CHECK(stat(b, "sram.reads") > 0);
    CHECK(stat(b, "sram.levels_on_chip") == 4);
    // Its footprint is the levels' records: every level store and Z record of the run.
    uint64_t level_bytes = 0;
    for (int l = 0; l <= 3; ++l) {
        for (const auto& [begin, end] : stored.store().level_ranges(l)) level_bytes += end - begin;
    }
    CHECK(stat(b, "sram.footprint_bytes") == level_bytes);
    // The accumulator's running records and the values stay in the pyramid memory.
    CHECK(stat(b, "memory.accumulator.reads") > 0);
    ControllerConfig tiny = flat;
    tiny.memory.sram.bytes = 16;
    // Too small for level 0: it holds nothing (as for the accumulation buffer's one full level),
    // every access goes to the pyramid memory, and the stats say what level 0 needed.
    Controller nothing(*renderer, lattice, p, tiny);
    const ControllerResult c = nothing.run();
    CHECK(c.reconstruction.padded == a.reconstruction.padded);
    CHECK(stat(c, "sram.levels_on_chip") == 0);
    CHECK(stat(c, "sram.reads") + stat(c, "sram.writes") == 0);
    CHECK(stat(c, "memory.reads") == stat(a, "memory.reads"));
    CHECK(stat(c, "sram.level0_bytes") ==
          nothing.store().level_ranges(0)[0].second - nothing.store().level_ranges(0)[0].first);
    // A level store of level 0 only: "coarsest-first" holds one level.
    ControllerConfig one = flat;
    one.memory.sram.bytes = stored.store().level_ranges(0)[0].second - stored.store().level_ranges(0)[0].first;
    Controller coarse(*renderer, lattice, p, one);
    CHECK(coarse.run().stats.at("sram.levels_on_chip").get<uint64_t>() == 1);
}

TEST_CASE("records in level order: a level's points are one slice of every per-pixel region", "[controller][memory][sram]") {
    auto renderer = softshadow();
    const Lattice lattice(45, 31, 3);
    HierarchicalParams p = params(3, 5.0, 5);
    p.demodulate = true;
    p.geometry_criterion = true;
    p.primary_spp = 1;
    const std::vector<uint32_t> n = samples_per_level(lattice, p.spp, p.alpha);
    const PyramidStore raster(lattice, WordFormat::fp32(), n, 5, true, true, RecordLayout{});
    const PyramidStore level(lattice, WordFormat::fp32(), n, 5, true, true, RecordLayout{true, true, true});
    CHECK(level.footprint_bytes() == raster.footprint_bytes());
    // Every per-pixel address is used once, and each lies in level_ranges() of its pixel's level.
    std::set<uint64_t> seen;
    const auto inside = [&](uint64_t address, int l) {
        for (const auto& [begin, end] : level.level_ranges(l)) {
            if (address >= begin && address < end) return true;
        }
        return false;
    };
    bool all_inside = true;
    for (const Pixel& q : lattice.lattice_points(3)) {
        const int l = lattice.level_of(q);
        for (const uint64_t a : {level.running_address(q), level.localized_address(q), level.value_address(q),
                                 level.output_address(q), level.geometry_address(q), level.iz_address(q)}) {
            seen.insert(a);
            all_inside = all_inside && inside(a, l);
        }
    }
    CHECK(seen.size() == 6 * static_cast<size_t>(lattice.padded_pixels()));
    CHECK(all_inside);
    // Λ_0's points come first.
    CHECK(level.running_address(lattice.lattice_points(0).back()) == (lattice.points(0) - 1) * uint64_t{level.record_bytes()});
    // In the controller: the same image and the same accesses; with a level store more of them
    // on chip than in raster order (Λ_0's per-pixel records join its level store).
    ControllerConfig flat;
    flat.scan_out.enabled = false;
    flat.memory.sram.bytes = 256 << 10;
    ControllerConfig ordered = flat;
    ordered.memory.record_order = "level";
    Controller a(*renderer, lattice, p, flat);
    Controller b(*renderer, lattice, p, ordered);
    const ControllerResult ra = a.run(), rb = b.run();
    CHECK(rb.reconstruction.padded == ra.reconstruction.padded);
    const auto stat = [](const ControllerResult& r, const char* key) { return r.stats.at(key).get<uint64_t>(); };
    CHECK(stat(rb, "memory.reads") + stat(rb, "sram.reads") == stat(ra, "memory.reads") + stat(ra, "sram.reads"));
    CHECK(stat(rb, "memory.writes") + stat(rb, "sram.writes") == stat(ra, "memory.writes") + stat(ra, "sram.writes"));
    CHECK(stat(rb, "sram.reads") + stat(rb, "sram.writes") > 2 * (stat(ra, "sram.reads") + stat(ra, "sram.writes")));
    CHECK(stat(rb, "sram.accumulator.read_bytes") > 0);  // the running records of coarse points
    CHECK(to_json(ordered)["memory"]["record_order"] == "level");
    CHECK(!to_json(flat)["memory"].contains("record_order"));
    CHECK_THROWS_WITH(config_from_json(nlohmann::json::parse(R"({"memory": {"record_order": "morton"}})"), "o.json"),
                      Catch::Contains("memory.record_order") && Catch::Contains("raster, level"));
}

TEST_CASE("records without the depth words are 8 bytes smaller and change nothing but the traffic", "[controller][memory]") {
    auto renderer = softshadow();
    const Lattice lattice(45, 31, 3);
    const HierarchicalParams p = params(3, 5.0, 5);
    ControllerConfig full;
    full.scan_out.enabled = false;
    ControllerConfig packed = full;
    packed.memory.record_depth_words = false;
    Controller a(*renderer, lattice, p, full);
    Controller b(*renderer, lattice, p, packed);
    const ControllerResult ra = a.run(), rb = b.run();
    CHECK(a.store().record_bytes() == 4 + 9 * 4 + 8);
    CHECK(b.store().record_bytes() == 4 + 9 * 4);
    CHECK(rb.reconstruction.padded == ra.reconstruction.padded);
    const auto stat = [](const ControllerResult& r, const char* key) { return r.stats.at(key).get<uint64_t>(); };
    CHECK(stat(rb, "memory.reads") == stat(ra, "memory.reads"));
    CHECK(stat(rb, "memory.read_bytes") < stat(ra, "memory.read_bytes"));
    CHECK(to_json(packed)["memory"]["record_depth_words"] == false);
    CHECK(!to_json(full)["memory"].contains("record_depth_words"));
}

TEST_CASE("an accumulation buffer's records without min and max: 16 bytes, the same image, refused for m > 0",
          "[controller][memory]") {
    auto renderer = softshadow();
    const Lattice lattice(45, 31, 0);
    const HierarchicalParams p = params(0, 5.0, 5);
    ControllerConfig full;
    full.scan_out.enabled = false;
    ControllerConfig lean = full;
    lean.memory.record_depth_words = false;
    lean.memory.record_min_max = false;
    Controller a(*renderer, lattice, p, full);
    Controller b(*renderer, lattice, p, lean);
    const ControllerResult ra = a.run(), rb = b.run();
    CHECK(b.store().record_bytes() == 4 + 3 * 4);  // the count and the three sums
    CHECK(rb.reconstruction.padded == ra.reconstruction.padded);
    const auto stat = [](const ControllerResult& r, const char* key) { return r.stats.at(key).get<uint64_t>(); };
    CHECK(stat(rb, "memory.reads") == stat(ra, "memory.reads"));
    CHECK(stat(rb, "memory.accumulator.read_bytes") * 48 == stat(ra, "memory.accumulator.read_bytes") * 16);
    CHECK(to_json(lean)["memory"]["record_min_max"] == false);
    CHECK(!to_json(full)["memory"].contains("record_min_max"));
    const Lattice deep(45, 31, 3);
    CHECK_THROWS_WITH(Controller(*renderer, deep, params(3, 5.0, 5), lean),
                      Catch::Contains("memory.record_min_max") && Catch::Contains("m = 3"));
}

namespace {

std::string source_text(const std::string& relative) {
    std::ifstream in(std::string(HAB_SOURCE_DIR) + "/" + relative, std::ios::binary);
    REQUIRE(in);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void leaf_keys(const nlohmann::json& json, const std::string& prefix, std::set<std::string>& keys) {
    for (auto it = json.begin(); it != json.end(); ++it) {
        if (it->is_object()) {
            leaf_keys(*it, prefix + it.key() + ".", keys);
        } else {
            keys.insert(prefix + it.key());
        }
    }
}

}  // namespace

TEST_CASE("the sample configuration file is the declared defaults, byte for byte", "[controller][config]") {
    const std::string path = std::string(HAB_SOURCE_DIR) + "/hw_model/controller/default_config.json";
    const ControllerConfig config = load_config(path);
    CHECK(to_json(config) == to_json(ControllerConfig{}));
    // `hab config` prints exactly this; regenerate the file with `build/hab config > …`.
    CHECK(source_text("hw_model/controller/default_config.json") == to_json(ControllerConfig{}).dump(2) + "\n");
    CHECK_THROWS_WITH(load_config("/nonexistent/hw.json"), Catch::Contains("/nonexistent/hw.json"));
}

TEST_CASE("docs/controller.md's parameter table is the units' declarations", "[controller][config]") {
    const std::string doc = source_text("docs/controller.md");
    const std::string begin = "<!-- parameters: `build/hab config --markdown` prints this table -->\n";
    const std::string end = "<!-- end of parameters -->";
    const size_t from = doc.find(begin);
    REQUIRE(from != std::string::npos);
    const size_t to = doc.find(end, from);
    REQUIRE(to != std::string::npos);
    // Regenerate with `build/hab config --markdown` between the two markers.
    CHECK(doc.substr(from + begin.size(), to - from - begin.size()) == parameter_table_markdown(parameter_rows()));
}

TEST_CASE("every key of the resolved configuration is declared once, with a row of the table", "[controller][config]") {
    // Every conditional key present: a fixed-point word, a DRAM, a level store, the record options.
    ControllerConfig all;
    all.word_format = WordFormat::fixed(6, 10);
    all.memory.kind = "dram";
    all.memory.sram.bytes = 4096;
    all.memory.record_depth_words = false;
    all.memory.record_min_max = false;
    all.memory.record_order = "level";
    all.memory.cache.bytes = 4096;
    all.renderer_port.order = "tile";
    all.renderer_port.tile_points = 8;
    all.renderer_port.tile_samples = 4;
    const nlohmann::json resolved = to_json(all);
    std::set<std::string> written;
    leaf_keys(resolved, "", written);
    std::set<std::string> documented;
    for (const ParameterRow& row : parameter_rows()) {
        CHECK(documented.insert(row.key).second);  // no key twice
        CHECK(!row.meaning.empty());
    }
    CHECK(written == documented);
    // The resolved form reads back to itself, and the defaults leave the conditional keys out.
    CHECK(to_json(config_from_json(resolved, "all.json")) == resolved);
    std::set<std::string> defaults;
    leaf_keys(to_json(ControllerConfig{}), "", defaults);
    for (const char* key : {"memory.kind", "memory.dram.preset", "memory.sram.bytes", "memory.record_order",
                            "memory.cache.bytes", "renderer_port.order", "renderer_port.tile_points",
                            "word_format.integer_bits"}) {
        CHECK(defaults.count(key) == 0);
    }
}

TEST_CASE("the failsafe mask is walked hierarchically: empty tiles are culled and cost nothing", "[controller][failsafe]") {
    const Lattice lattice(33, 33, 4);  // 2 x 2 root tiles of 16 x 16 plus the last row and column
    const std::vector<Pixel> pending = {{3, 5}, {20, 20}};
    const FailsafeRequester::Walk w = FailsafeRequester::walk(lattice, pending);
    CHECK(w.pixels.size() == 2);
    // each pending pixel: a path of 5 tiles (16, 8, 4, 2, 1) from its root tile
    CHECK(w.visited == 10);
    // culled: the other 3 siblings at each of the 4 splits of both paths, plus the 7 root
    // tiles (of 3 x 3: the 16-wide tiles and the 1-wide last row/column) without a point
    CHECK(w.culled == 2 * 4 * 3 + 7);
    const FailsafeRequester::Walk none = FailsafeRequester::walk(lattice, {});
    CHECK(none.visited == 0);
    CHECK(none.pixels.empty());
}

TEST_CASE("back-pressure inside the model: a one-slot fragment link stalls the renderer port", "[controller][timing]") {
    auto renderer = softshadow();
    const Lattice lattice(33, 17, 3);
    ControllerConfig config;
    config.links.fragments = LinkParams{1, 1, 1};
    config.memory.latency_cycles = 30;
    config.accumulator.max_outstanding = 2;
    Controller controller(*renderer, lattice, params(3, 4.0, 4), config);
    const ControllerResult result = controller.run();
    const uint64_t stalls = result.stats.at("renderer.output_stall_cycles").get<uint64_t>();
    CHECK(stalls > 0);
    CHECK(result.stats.at("unit.renderer_port.stall_cycles").get<uint64_t>() == stalls);
    // the same frame with room everywhere takes fewer cycles and stalls less
    ControllerConfig roomy;
    Controller fast(*renderer, lattice, params(3, 4.0, 4), roomy);
    const ControllerResult r2 = fast.run();
    CHECK(r2.reconstruction_cycles < result.reconstruction_cycles);
    CHECK(r2.reconstruction.padded == result.reconstruction.padded);  // timing never changes values
}

TEST_CASE("statistics: names, accounting and consistency", "[controller][stats]") {
    auto renderer = softshadow();
    const Lattice lattice(40, 23, 3);
    const HierarchicalParams p = params(3, 4.0, 4);
    const Reconstruction golden = reconstruct_hierarchical<float>(*renderer, lattice, p);
    Controller controller(*renderer, lattice, p, ControllerConfig{});
    const ControllerResult r = controller.run();
    const nlohmann::json& s = r.stats;
    CHECK(s.at("cycles.total").get<uint64_t>() == r.cycles);
    CHECK(s.at("accumulator.samples").get<uint64_t>() == golden.shaded_samples);
    CHECK(s.at("renderer.fragments").get<uint64_t>() == golden.shaded_samples);
    const auto counts = golden.flag_counts();
    for (int f = 0; f < kPointFlagCount; ++f) {
        CHECK(s.at(std::string("points.") + to_string(static_cast<PointFlag>(f))).get<uint64_t>() == counts[static_cast<size_t>(f)]);
    }
    // every sample is one read and at least one write of a record
    CHECK(s.at("memory.accumulator.reads").get<uint64_t>() == golden.shaded_samples);
    CHECK(s.at("memory.accumulator.writes").get<uint64_t>() == golden.shaded_samples + s.at("accumulator.scatter_writes").get<uint64_t>());
    CHECK(s.at("memory.reads").get<uint64_t>() ==
          s.at("memory.accumulator.reads").get<uint64_t>() + s.at("memory.refiner.reads").get<uint64_t>() +
              s.at("memory.scan_out.reads").get<uint64_t>());
    // sample-major: drawn_0 geometry submissions for the estimation, one per masked sample
    const auto drawn = samples_drawn_per_level(golden.n_per_level);
    CHECK(s.at("renderer.geometry_submissions").get<uint64_t>() >= drawn[0]);
    CHECK(s.at("renderer.estimation_passes").get<uint64_t>() <= 4);
    for (int l = 1; l <= 3; ++l) {
        const std::string key = "level." + std::to_string(l) + ".complete_cycle";
        CHECK(s.at(key).get<uint64_t>() > s.at("level." + std::to_string(l - 1) + ".complete_cycle").get<uint64_t>());
    }
    CHECK(s.at("scan_out.frames_at_level.3").get<uint64_t>() == 1);
    for (const std::string unit : {"pass_scheduler", "renderer_port", "sample_accumulator", "refiner", "failsafe_requester",
                                   "scan_out", "pyramid_memory"}) {
        const std::string prefix = "unit." + unit + ".";
        CHECK(s.at(prefix + "busy_cycles").get<uint64_t>() + s.at(prefix + "stall_cycles").get<uint64_t>() +
                  s.at(prefix + "idle_cycles").get<uint64_t>() ==
              r.cycles);
    }
}

TEST_CASE("level-major completes the coarse levels earlier, with more geometry submissions", "[controller][schedule]") {
    auto renderer = softshadow();
    const Lattice lattice(65, 33, 4);
    const HierarchicalParams p = params(4, 4.0, 4);
    Controller sample_major(*renderer, lattice, p, ControllerConfig{}, SchedulePolicy::sample_major);
    Controller level_major(*renderer, lattice, p, ControllerConfig{}, SchedulePolicy::level_major);
    const ControllerResult a = sample_major.run();
    const ControllerResult b = level_major.run();
    CHECK(b.stats.at("level.0.complete_cycle").get<uint64_t>() < a.stats.at("level.0.complete_cycle").get<uint64_t>());
    CHECK(b.stats.at("renderer.geometry_submissions").get<uint64_t>() > a.stats.at("renderer.geometry_submissions").get<uint64_t>());
    CHECK(a.reconstruction.padded == b.reconstruction.padded);
}

TEST_CASE("NaN and Inf radiance are zeroed and counted, never poisoning the pyramid", "[controller][nonfinite]") {
    auto renderer = integrand_renderer([](const SampleContext& s) {
        ShadedSample out = grey(0.5);
        if (s.pixel.x == 3 && s.sample_index == 1) out.radiance[0] = std::numeric_limits<float>::quiet_NaN();
        if (s.pixel.x == 5 && s.sample_index == 0) out.radiance[2] = std::numeric_limits<float>::infinity();
        return out;
    });
    const Lattice lattice(17, 1, 2);
    Controller controller(*renderer, lattice, params(2, 4.0, 4), ControllerConfig{});
    const ControllerResult r = controller.run();
    CHECK(r.stats.at("accumulator.nonfinite_samples_zeroed").get<uint64_t>() >= 1);
    for (const Rgb& v : r.reconstruction.padded.pixels) CHECK(all_finite(v));
}

TEST_CASE("two controllers in one process keep their own state and statistics", "[controller][kernel]") {
    auto renderer = softshadow();
    const Lattice small(17, 9, 2), large(33, 17, 3);
    Controller a(*renderer, small, params(2, 4.0, 4), ControllerConfig{});
    Controller b(*renderer, large, params(3, 4.0, 4), ControllerConfig{}, SchedulePolicy::level_major);
    const ControllerResult rb = b.run();
    const ControllerResult ra = a.run();
    Controller a_alone(*renderer, small, params(2, 4.0, 4), ControllerConfig{});
    const ControllerResult ra_alone = a_alone.run();
    CHECK(ra.stats == ra_alone.stats);
    CHECK(ra.reconstruction.padded == ra_alone.reconstruction.padded);
    CHECK(ra.stats.at("cycles.total") != rb.stats.at("cycles.total"));
}

TEST_CASE("scan-out shows each completed level interpolated, coarse to fine, the last frame exact", "[controller][scanout]") {
    auto renderer = softshadow();
    const Lattice lattice(65, 33, 4);
    const HierarchicalParams p = params(4, 4.0, 4);
    const Reconstruction golden = reconstruct_hierarchical<float>(*renderer, lattice, p);
    ControllerConfig config;
    config.scan_out.pixel_clock_mhz = 4000.0;  // 4 display pixels per core cycle: many frames
    Controller controller(*renderer, lattice, p, config, SchedulePolicy::level_major);
    std::vector<int> levels;
    uint64_t checked = 0, bad = 0;
    controller.on_frame = [&](const Image& frame, int level, uint64_t) {
        levels.push_back(level);
        const int s = lattice.stride(level);
        for (int y = 0; y < lattice.height(); ++y) {
            for (int x = 0; x < lattice.width(); ++x) {
                const int x0 = x / s * s, y0 = y / s * s;
                const int x1 = std::min(x0 + s, lattice.padded_width() - 1), y1 = std::min(y0 + s, lattice.padded_height() - 1);
                for (int c = 0; c < kChannels; ++c) {
                    const float v = frame.at(x, y)[c];
                    if (x == x0 && y == y0) {  // a lattice point: its final value, exactly
                        bad += v != golden.padded.at(x, y)[c];
                    } else {  // bilinear: within the corners' range
                        const float corners[4] = {golden.padded.at(x0, y0)[c], golden.padded.at(x1, y0)[c],
                                                  golden.padded.at(x0, y1)[c], golden.padded.at(x1, y1)[c]};
                        const float lo = *std::min_element(corners, corners + 4), hi = *std::max_element(corners, corners + 4);
                        bad += v < lo - 1e-6f || v > hi + 1e-6f;
                    }
                    ++checked;
                }
            }
        }
    };
    const ControllerResult r = controller.run();
    REQUIRE(levels.size() >= 3);
    CHECK(std::is_sorted(levels.begin(), levels.end()));
    CHECK(levels.front() < 4);
    CHECK(levels.back() == 4);
    CHECK(bad == 0);
    CHECK(checked > 0);
    CHECK(r.display == golden.cropped());
    CHECK(r.stats.at("scan_out.frames").get<uint64_t>() == levels.size());
}

// A watchdog shorter than the memory latency: the first quiet stretch trips it.
ControllerConfig watchdog_trip_config() {
    ControllerConfig config;
    config.memory.latency_cycles = 200;
    config.renderer_port.submission_setup_cycles = 0;
    config.watchdog_cycles = 50;
    return config;
}

TEST_CASE("the watchdog names what each controller unit waits on", "[controller][watchdog]") {
    auto renderer = softshadow();
    const Lattice lattice(17, 9, 2);
    const ControllerConfig config = watchdog_trip_config();
    Controller controller(*renderer, lattice, params(2, 4.0, 4), config);
    try {
        controller.run();
        FAIL("the watchdog did not fire");
    } catch (const std::runtime_error& error) {
        const std::string what = error.what();
        INFO(what);
        CHECK(what.find("watchdog: nothing moved for 50 cycles") != std::string::npos);
        for (const char* unit : {"pass_scheduler", "renderer_port", "sample_accumulator", "refiner", "failsafe_requester",
                                 "scan_out", "pyramid_memory"}) {
            CHECK(what.find(std::string("  ") + unit + " (") != std::string::npos);
        }
        CHECK(what.find("access(es) in flight") != std::string::npos);
    }
}

namespace {

// One run of the model, with every callback's cycle recorded.
struct RecordedRun {
    std::optional<ControllerResult> result;
    std::vector<uint64_t> pass_cycles, level_cycles, frame_cycles;
    uint64_t skipped = 0;
};

RecordedRun run_recorded(Renderer& renderer, const Lattice& lattice, const HierarchicalParams& p, const ControllerConfig& config,
                         SchedulePolicy policy, bool fast_forward) {
    RecordedRun out;
    Controller controller(renderer, lattice, p, config, policy);
    controller.simulator().set_fast_forward(fast_forward);
    controller.on_pass_done = [&](const PassRequest&, uint64_t cycle, const PyramidStore&) { out.pass_cycles.push_back(cycle); };
    controller.on_level_done = [&](int, uint64_t cycle, const PyramidStore&) { out.level_cycles.push_back(cycle); };
    controller.on_frame = [&](const Image&, int, uint64_t cycle) { out.frame_cycles.push_back(cycle); };
    out.result.emplace(controller.run());
    out.skipped = controller.simulator().skipped_cycles();
    return out;
}

}  // namespace

TEST_CASE("fast-forward skips quiet cycles exactly as ticking them would", "[controller][kernel][timing]") {
    auto renderer = softshadow();
    struct Case {
        const char* name;
        int width, height, levels;
        double spp, alpha;
        SchedulePolicy policy;
        ControllerConfig config;
    };
    std::vector<Case> cases;
    cases.push_back({"defaults", 64, 48, 4, 4.0, 0.3, SchedulePolicy::sample_major, ControllerConfig{}});
    cases.push_back({"defaults, level-major", 64, 48, 4, 4.0, 0.3, SchedulePolicy::level_major, ControllerConfig{}});
    {
        ControllerConfig c;  // slow, conflicting memory; few contexts; fixed point
        c.memory.banks = 3;
        c.memory.bank_interleave_bytes = 48;
        c.memory.latency_cycles = 37;
        c.memory.bytes_per_cycle = 16;
        c.memory.bank_busy_cycles = 9;
        c.refiner.compute_latency_cycles = 0;
        c.refiner.max_outstanding_points = 3;
        c.accumulator.max_outstanding = 5;
        c.word_format = WordFormat::fixed(3, 10);
        cases.push_back({"slow memory", 45, 31, 3, 5.0, 0.3, SchedulePolicy::level_major, c});
    }
    {
        ControllerConfig c;  // a display faster than the core, narrow links with latency, long walks
        c.scan_out.pixel_clock_mhz = 2000;
        c.scan_out.max_outstanding = 4;
        c.links.fragments = LinkParams{3, 2, 3};
        c.links.memory_requests = LinkParams{2, 1, 1};
        c.links.memory_responses = LinkParams{2, 1, 2};
        c.links.control = LinkParams{2, 1, 1};
        c.links.pass_requests = LinkParams{3, 1, 1};
        c.renderer_port.fragments_per_cycle = 7;
        c.renderer_port.submission_setup_cycles = 300;
        c.failsafe.cycles_per_tile = 40;
        c.refiner.compute_latency_cycles = 90;
        cases.push_back({"narrow links, fast display", 41, 29, 3, 6.0, 0.3, SchedulePolicy::level_major, c});
        cases.push_back({"narrow links, alpha 2.5", 41, 29, 3, 40.0, 2.5, SchedulePolicy::sample_major, c});
    }
    {
        ControllerConfig c;
        c.scan_out.enabled = false;
        c.word_format = WordFormat::fp16();
        cases.push_back({"no scan-out, fp16", 33, 17, 2, 3.0, 0.3, SchedulePolicy::sample_major, c});
    }
    for (const char* preset : {"lpddr4-3200", "hbm2"}) {
        ControllerConfig c;  // the DRAM model, with a short refresh interval so that refreshes fall in the run
        c.memory.kind = "dram";
        c.memory.dram = dram_preset(preset);
        c.memory.dram.t_refi = 2 * c.memory.dram.t_rfc;
        c.memory.dram.queue_depth = 6;
        cases.push_back({preset, 45, 31, 3, 5.0, 0.3, SchedulePolicy::sample_major, c});
    }
    {
        ControllerConfig c;  // an on-chip level store in front of a DRAM
        c.memory.kind = "dram";
        c.memory.dram = dram_preset("hbm2");
        c.memory.sram.bytes = 40000;
        c.memory.sram.ports = 1;
        c.memory.sram.banks = 2;
        cases.push_back({"level store", 45, 31, 3, 5.0, 0.3, SchedulePolicy::level_major, c});
        c.memory.cache.bytes = 2048;  // and a record cache evicting all the time, fed tile by tile
        c.memory.cache.ways = 2;
        c.memory.cache.mshrs = 4;
        c.memory.cache.writeback_buffer = 3;
        c.renderer_port.order = "tile";
        c.renderer_port.tile_points = 5;
        c.renderer_port.tile_samples = 2;
        cases.push_back({"record cache, tile order", 45, 31, 3, 5.0, 0.3, SchedulePolicy::sample_major, c});
    }
    for (const Case& k : cases) {
        INFO(k.name);
        const Lattice lattice(k.width, k.height, k.levels);
        HierarchicalParams p = params(k.levels, k.spp, static_cast<int>(k.spp + 0.5));
        p.alpha = k.alpha;
        const RecordedRun ticked = run_recorded(*renderer, lattice, p, k.config, k.policy, false);
        const RecordedRun skipped = run_recorded(*renderer, lattice, p, k.config, k.policy, true);
        CHECK(ticked.skipped == 0);
        CHECK(skipped.skipped > 0);
        CHECK(skipped.result->cycles == ticked.result->cycles);
        CHECK(skipped.result->stats == ticked.result->stats);  // every counter, busy/stall/idle cycles included
        CHECK(skipped.pass_cycles == ticked.pass_cycles);
        CHECK(skipped.level_cycles == ticked.level_cycles);
        CHECK(skipped.frame_cycles == ticked.frame_cycles);
        CHECK(skipped.result->display == ticked.result->display);
        CHECK(skipped.result->reconstruction.padded == ticked.result->reconstruction.padded);
        CHECK(skipped.result->reconstruction.flags == ticked.result->reconstruction.flags);
    }
}

TEST_CASE("the watchdog fires at the same cycle with and without fast-forward", "[controller][watchdog]") {
    auto renderer = softshadow();
    const Lattice lattice(17, 9, 2);
    const ControllerConfig config = watchdog_trip_config();
    std::string messages[2];
    for (int fast = 0; fast < 2; ++fast) {
        Controller controller(*renderer, lattice, params(2, 4.0, 4), config);
        controller.simulator().set_fast_forward(fast == 1);
        try {
            controller.run();
            FAIL("the watchdog did not fire");
        } catch (const std::runtime_error& error) {
            messages[fast] = error.what();
        }
        if (fast == 1) CHECK(controller.simulator().skipped_cycles() > 0);
    }
    CHECK(messages[0].find("watchdog: nothing moved for 50 cycles (at cycle ") != std::string::npos);
    CHECK(messages[1] == messages[0]);
}

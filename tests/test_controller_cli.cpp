// `hab sim` as a user runs it: exit codes and messages, the statistics file (configuration,
// hash, counters), no files left behind on failure, and the image equal to `hab render
// --precision fp32` bit for bit (the equality claim, through the command line).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"
#include "tests/hab_process.hpp"

namespace fs = std::filesystem;

namespace {

using hab::test::contains;
using hab::test::read_text;
using Run = hab::test::HabRun;

// Runs in `work`, so that `work` holds only what hab wrote; the captured output lies beside it.
struct Sandbox : hab::test::TemporaryDirectory {
    fs::path work;
    Sandbox() : TemporaryDirectory("hab-sim"), work(root / "work") { fs::create_directory(work); }
    std::string path(const std::string& name) const { return (work / name).string(); }
    void write(const std::string& name, const std::string& text) const { std::ofstream(work / name) << text; }
    std::set<std::string> entries() const {
        std::set<std::string> names;
        for (const auto& e : fs::directory_iterator(work)) names.insert(e.path().filename().string());
        return names;
    }
    Run hab(const std::vector<std::string>& args) const { return hab::test::run_hab(work, root, args); }
};

const std::vector<std::string> kTiny = {"sim", "--scene", "softshadow", "--width", "33", "--height", "17", "--levels", "3", "--spp", "4"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

}  // namespace

TEST_CASE("hab sim writes the image, the statistics and prints cycles per second", "[controller][cli]") {
    Sandbox box;
    box.write("hw.json", R"({"memory": {"latency_cycles": 12}, "word_format": {"type": "fp32"}})");
    const Run run = box.hab(with(kTiny, {"--hw", "hw.json", "--stats", "stats.json", "--out", "sim.exr"}));
    INFO(run.out << run.err);
    REQUIRE(run.exit_code == 0);
    CHECK(contains(run.out, "simulated cycles per second: "));
    CHECK(box.entries() == std::set<std::string>{"hw.json", "sim.exr", "stats.json"});
    const nlohmann::json stats = nlohmann::json::parse(read_text(box.work / "stats.json"));
    CHECK(stats.at("configuration").at("hardware").at("memory").at("latency_cycles") == 12);
    CHECK(stats.at("configuration").at("hardware").at("memory").at("banks") == 8);  // defaults resolved
    CHECK(stats.at("configuration").at("run").at("width") == 33);
    CHECK(stats.at("configuration_hash").get<std::string>().size() == 16);
    CHECK(stats.at("stats").at("cycles.total").get<uint64_t>() > 0);
    CHECK(stats.at("stats").contains("unit.refiner.busy_cycles"));
    CHECK(stats.at("host").at("simulated_cycles_per_second").get<double>() > 0.0);
    const auto attributes = hab::read_exr_attributes(box.path("sim.exr"));
    bool hash_found = false;
    for (const auto& [key, value] : attributes) hash_found |= key == "config_hash" && value == stats.at("configuration_hash");
    CHECK(hash_found);

    // The same hardware twice: the same hash; another latency: another hash.
    box.write("hw2.json", R"({"memory": {"latency_cycles": 13}})");
    const Run again = box.hab(with(kTiny, {"--hw", "hw2.json", "--stats", "stats2.json", "--out", "sim2.exr"}));
    REQUIRE(again.exit_code == 0);
    const nlohmann::json stats2 = nlohmann::json::parse(read_text(box.work / "stats2.json"));
    CHECK(stats2.at("configuration_hash") != stats.at("configuration_hash"));
}

TEST_CASE("infinite thresholds are constants of the refiner's comparators, never saturated words", "[controller][cli][word]") {
    // An infinite T localizes by no contrast; in any word format it stays infinite (it is not a
    // word of the pyramid), so nothing saturates on a scene whose values fit the format.
    Sandbox box;
    for (const char* format : {"fp32", "fp16", "bfloat16"}) {
        INFO(format);
        box.write("hw.json", std::string(R"({"word_format": {"type": ")") + format + R"("}})");
        const Run run = box.hab(with(kTiny, {"--hw", "hw.json", "--thresholds", "inf,inf,inf", "--stats", "s.json",
                                             "--out", "s.exr"}));
        INFO(run.out << run.err);
        REQUIRE(run.exit_code == 0);
        const nlohmann::json stats = nlohmann::json::parse(read_text(box.work / "s.json"));
        CHECK(stats.at("stats").at("refiner.saturated_words") == 0);
        CHECK(stats.at("stats").at("localization.reason.candidate_contrast") == 0);
        CHECK(stats.at("stats").at("localization.reason.inherent_contrast") == 0);
    }
}

TEST_CASE("hab sim's image equals hab render --precision fp32 bit for bit", "[controller][cli][equality]") {
    Sandbox box;
    for (const std::string schedule : {"sample-major", "level-major"}) {
        const Run sim = box.hab(with(kTiny, {"--schedule", schedule, "--out", "sim.exr"}));
        REQUIRE(sim.exit_code == 0);
        const Run render = box.hab({"render", "--scene", "softshadow", "--width", "33", "--height", "17", "--levels", "3", "--spp", "4", "--precision",
                                    "fp32", "--out", "render.exr"});
        REQUIRE(render.exit_code == 0);
        CHECK(hab::read_exr(box.path("sim.exr")) == hab::read_exr(box.path("render.exr")));
    }
}

TEST_CASE("hab sim --dump writes the per-level layout, at the end it equals hab render --dump (fp32)", "[controller][cli][dump]") {
    Sandbox box;
    REQUIRE(box.hab(with(kTiny, {"--dump", "sim-dump.exr", "--out", "sim.exr"})).exit_code == 0);
    REQUIRE(box.hab({"render", "--scene", "softshadow", "--width", "33", "--height", "17", "--levels", "3", "--spp", "4", "--precision", "fp32",
                     "--dump", "render-dump.exr", "--out", "render.exr"})
                .exit_code == 0);
    const hab::PyramidSnapshot sim = hab::read_level_dump(box.path("sim-dump.exr"));
    const hab::PyramidSnapshot golden = hab::read_level_dump(box.path("render-dump.exr"));
    REQUIRE(sim.levels.size() == 4);
    REQUIRE(golden.levels.size() == 4);
    CHECK(sim.pass == -1);
    for (size_t l = 0; l < 4; ++l) {
        INFO("level " << l);
        CHECK(sim.levels[l].reconstructed == golden.levels[l].reconstructed);
        CHECK(sim.levels[l].estimate == golden.levels[l].estimate);
        CHECK(sim.levels[l].min == golden.levels[l].min);
        CHECK(sim.levels[l].max == golden.levels[l].max);
        CHECK(sim.levels[l].samples == golden.levels[l].samples);
        CHECK(sim.levels[l].corrector == golden.levels[l].corrector);
        CHECK(sim.levels[l].flags == golden.levels[l].flags);
    }
    // After the first pass boundary: fewer samples in, nothing reconstructed yet (sample-major).
    REQUIRE(box.hab(with(kTiny, {"--dump", "pass0.exr", "--dump-after", "pass:0", "--out", "sim.exr"})).exit_code == 0);
    const hab::PyramidSnapshot early = hab::read_level_dump(box.path("pass0.exr"));
    CHECK(early.pass == 0);
    uint64_t early_samples = 0, final_samples = 0;
    for (size_t k = 0; k < early.levels[3].samples.size(); ++k) {
        early_samples += early.levels[3].samples[k];
        final_samples += sim.levels[3].samples[k];
        CHECK(early.levels[3].reconstructed[k] == hab::Rgb{});
    }
    CHECK(early_samples < final_samples);
    // After level 1: levels 0 and 1 reconstructed as at the end, level 2's new points not yet.
    REQUIRE(box.hab(with(kTiny, {"--dump", "level1.exr", "--dump-after", "level:1", "--out", "sim.exr"})).exit_code == 0);
    const hab::PyramidSnapshot mid = hab::read_level_dump(box.path("level1.exr"));
    CHECK(mid.levels[1].reconstructed == sim.levels[1].reconstructed);
    CHECK(mid.levels[2].reconstructed != sim.levels[2].reconstructed);
}

TEST_CASE("hab sim: usage errors exit 2, runtime errors exit 1, and leave no file", "[controller][cli]") {
    Sandbox box;
    box.write("unknown.json", R"({"memory": {"latency": 3}})");
    box.write("range.json", R"({"memory": {"banks": 0}})");
    box.write("broken.json", R"({"memory": )");
    const std::set<std::string> before = box.entries();
    struct Case {
        std::vector<std::string> args;
        int exit_code;
        std::string message;
    };
    const std::vector<Case> cases = {
        {{"--hw", "unknown.json"}, 2, "unknown.json: memory.latency: unknown key"},
        {{"--hw", "range.json"}, 2, "range.json: memory.banks: must be in [1, 1024], got 0"},
        {{"--hw", "broken.json"}, 1, "broken.json: not valid JSON"},
        {{"--hw", "missing.json"}, 1, "missing.json: cannot open"},
        {{"--schedule", "random"}, 2, "--schedule: unknown schedule 'random'"},
        {{"--spp", "0"}, 2, "--spp"},
        {{"--scene", "nothing"}, 2, "--scene: unknown scene 'nothing'"},
        {{"--stats", "no/such/dir/stats.json"}, 1, "--stats"},
        {{"--levels", "6", "--spp", "0.01"}, 2, "N_0 = 0"},
        {{"--dump-after", "pass:1"}, 2, "--dump-after needs --dump"},
        {{"--dump", "d.exr", "--dump-after", "frame:1"}, 2, "--dump-after: expected pass:K or level:L"},
        {{"--dump", "d.exr", "--dump-after", "level:9"}, 2, "beyond the finest level 3"},
        {{"--dump", "d.exr", "--dump-after", "pass:500"}, 2, "the frame took only"},
        {{"--trace", "t.vcd", "--dump", "d.exr", "--dump-after", "pass:500"}, 2, "the frame took only"},
        {{"--trace-window", "5"}, 2, "--trace-window"},
        {{"--t1-scale", "-1"}, 2, "--t1-scale"},
        {{"--lmax", "0"}, 2, "--lmax"},
    };
    for (const Case& c : cases) {
        const Run run = box.hab(with(with(kTiny, c.args), {"--out", "out.exr", "--stats", c.args[0] == "--stats" ? c.args[1] : "s.json"}));
        INFO(c.args[0] << " " << c.args[1] << ": " << run.err);
        CHECK(run.exit_code == c.exit_code);
        CHECK(contains(run.err, "hab sim: error: "));
        CHECK(contains(run.err, c.message));
        CHECK(box.entries() == before);
    }
}

TEST_CASE("a final scan-out frame longer than the watchdog is movement, not a hang", "[controller][cli][watchdog]") {
    // 256x256: the final frame takes about 550,000 cycles after every other unit is done, with
    // the scan-out's reads in flight in the memory all along; a 100,000-cycle watchdog used to
    // fire there.
    Sandbox box;
    nlohmann::json config = nlohmann::json::parse(read_text(fs::path(HAB_SOURCE_DIR) / "hw_model/controller/default_config.json"));
    config["watchdog_cycles"] = 100000;
    box.write("hw.json", config.dump());
    const Run sim = box.hab({"sim", "--scene", "softshadow", "--width", "256", "--height", "256", "--spp", "1", "--hw",
                             "hw.json", "--out", "sim.exr"});
    INFO(sim.out << sim.err);
    CHECK(sim.exit_code == 0);
    CHECK_FALSE(contains(sim.err, "watchdog"));
    const std::string cycles = sim.out.substr(sim.out.find("cycles: "));
    CHECK(contains(cycles, "with the final scan-out frame"));
}

TEST_CASE("hab sim with a record cache and tile order prints them and writes the same image", "[controller][cli][cache]") {
    Sandbox box;
    box.write("dram.json", R"({"memory": {"kind": "dram"}})");
    box.write("cached.json",
              R"({"memory": {"kind": "dram", "cache": {"bytes": 8192}}, "renderer_port": {"order": "tile", "tile_points": 8}})");
    const Run plain = box.hab(with(kTiny, {"--hw", "dram.json", "--out", "plain.exr"}));
    const Run cached = box.hab(with(kTiny, {"--hw", "cached.json", "--stats", "stats.json", "--out", "cached.exr"}));
    INFO(cached.out << cached.err);
    REQUIRE(plain.exit_code == 0);
    REQUIRE(cached.exit_code == 0);
    CHECK(contains(cached.out, "record cache: 8192 bytes; line reads "));
    CHECK(contains(cached.out, "tiles of 8 points"));
    CHECK(contains(cached.out, ", record cache "));  // its energy in the energy line
    CHECK(!contains(plain.out, "record cache"));
    CHECK(hab::read_exr(box.path("cached.exr")) == hab::read_exr(box.path("plain.exr")));
    const nlohmann::json stats = nlohmann::json::parse(read_text(box.work / "stats.json"));
    CHECK(stats.at("configuration").at("hardware").at("memory").at("cache").at("bytes") == 8192);
    CHECK(stats.at("stats").at("cache.read_hits").get<uint64_t>() > 0);
    // A cache that is not a whole number of sets is refused naming the key, and nothing is written.
    box.write("bad.json", R"({"memory": {"cache": {"bytes": 1000}}})");
    const Run bad = box.hab(with(kTiny, {"--hw", "bad.json", "--out", "bad.exr"}));
    CHECK(bad.exit_code != 0);
    CHECK(contains(bad.err, "memory.cache.bytes"));
    CHECK(!fs::exists(box.work / "bad.exr"));
}

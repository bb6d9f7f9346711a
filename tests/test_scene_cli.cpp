// `--scene FILE.json` on the command line: `hab render/master/sim` take a scene file like a
// built-in scene (validation layer on), and a bad scene file fails before anything is rendered
// with a message naming the file, the place and the problem, and no output file.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cli/exr_io.hpp"
#include "hw_model/color.hpp"
#include "tests/hab_process.hpp"

namespace fs = std::filesystem;

namespace {

using hab::test::contains;
using hab::test::read_text;
using Run = hab::test::HabRun;

struct Sandbox : hab::test::ValidatedSandbox {
    Sandbox() : ValidatedSandbox("hab-scene-cli") {}
};

const std::string kCornellFile = std::string(HAB_SOURCE_DIR) + "/scenes/cornell.json";

bool same_pixels(const hab::Image& a, const hab::Image& b) {
    if (a.width != b.width || a.height != b.height) return false;
    for (int y = 0; y < a.height; ++y) {
        for (int x = 0; x < a.width; ++x) {
            for (int c = 0; c < hab::kChannels; ++c) {
                if (a.at(x, y)[c] != b.at(x, y)[c]) return false;
            }
        }
    }
    return true;
}

}  // namespace

TEST_CASE("hab render --scene scenes/cornell.json renders the built-in Cornell box's image") {
    const Sandbox box;
    const std::vector<std::string> common = {"--method", "hierarchical", "--width", "24", "--height", "20", "--spp", "4",
                                             "--levels", "2"};
    std::vector<std::string> from_file = {"render", "--scene", kCornellFile, "--out", "file.exr"};
    std::vector<std::string> builtin = {"render", "--scene", "cornell", "--out", "builtin.exr"};
    from_file.insert(from_file.end(), common.begin(), common.end());
    builtin.insert(builtin.end(), common.begin(), common.end());
    const Run a = box.hab(from_file);
    const Run b = box.hab(builtin);
    INFO(a.out << a.err << b.out << b.err);
    REQUIRE(a.exit_code == 0);
    REQUIRE(b.exit_code == 0);
    CHECK(a.err.empty());
    CHECK(contains(a.out, "scene: cornell"));
    CHECK(contains(a.out, "vulkan validation messages: 0"));
    CHECK(same_pixels(hab::read_exr(box.path("file.exr")), hab::read_exr(box.path("builtin.exr"))));
}

TEST_CASE("hab master and sim take a scene file, and --splitting overrides the file's") {
    const Sandbox box;
    const Run master = box.hab({"master", "--scene", kCornellFile, "--width", "12", "--height", "12", "--spp", "2",
                                "--out", "master.exr"});
    INFO(master.out << master.err);
    REQUIRE(master.exit_code == 0);
    CHECK(contains(master.out, "vulkan validation messages: 0"));
    CHECK(fs::exists(box.path("master.exr")));

    const Run sim = box.hab({"sim", "--scene", kCornellFile, "--width", "12", "--height", "12", "--spp", "2", "--levels",
                             "1", "--out", "sim.exr"});
    INFO(sim.out << sim.err);
    REQUIRE(sim.exit_code == 0);
    CHECK(fs::exists(box.path("sim.exr")));

    // A scene file with its own splitting: 4 light samples per sample unless --splitting says else.
    std::string text = read_text(kCornellFile);
    const std::string radiance = "\"radiance\": [18.387, 13.9873, 6.75357]";
    REQUIRE(text.find(radiance) != std::string::npos);
    text.replace(text.find(radiance), radiance.size(), radiance + ", \"splitting\": [2, 2]");
    {
        std::ofstream out(box.path("split.json"));
        out << text;
    }
    // (scenes/cornell.json names no mesh or texture, so a copy works in any directory.)
    const Run own = box.hab({"render", "--scene", "split.json", "--method", "accum", "--width", "8", "--height", "8",
                             "--spp", "2", "--out", "own.exr"});
    const Run one = box.hab({"render", "--scene", "split.json", "--splitting", "1", "--method", "accum", "--width", "8",
                             "--height", "8", "--spp", "2", "--out", "one.exr"});
    const Run plain = box.hab({"render", "--scene", "cornell", "--method", "accum", "--width", "8", "--height", "8",
                               "--spp", "2", "--out", "plain.exr"});
    const Run four = box.hab({"render", "--scene", "cornell", "--splitting", "4", "--method", "accum", "--width", "8",
                              "--height", "8", "--spp", "2", "--out", "four.exr"});
    INFO(own.out << own.err << one.out << one.err);
    REQUIRE(own.exit_code == 0);
    REQUIRE(one.exit_code == 0);
    REQUIRE(plain.exit_code == 0);
    REQUIRE(four.exit_code == 0);
    CHECK(same_pixels(hab::read_exr(box.path("own.exr")), hab::read_exr(box.path("four.exr"))));
    CHECK(same_pixels(hab::read_exr(box.path("one.exr")), hab::read_exr(box.path("plain.exr"))));
    CHECK_FALSE(same_pixels(hab::read_exr(box.path("own.exr")), hab::read_exr(box.path("plain.exr"))));
}

TEST_CASE("a bad scene file: exit 2, file, place and problem on stderr, no output file") {
    const Sandbox box;
    {
        std::ofstream out(box.path("bad.json"));
        out << R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40}, "lights": []})";
        std::ofstream syntax(box.path("syntax.json"));
        syntax << "{\n  \"camera\": [1, 2,\n}";
    }
    for (const char* command : {"render", "master", "sim"}) {
        INFO(command);
        const Run run = box.hab({command, "--scene", "bad.json", "--width", "8", "--height", "8", "--out", "out.exr"});
        INFO(run.out << run.err);
        CHECK(run.exit_code == 2);
        CHECK(contains(run.err, "bad.json: /camera/fov: unknown key"));
        CHECK_FALSE(fs::exists(box.path("out.exr")));
    }
    const Run syntax = box.hab({"render", "--scene", "syntax.json", "--out", "out.exr"});
    INFO(syntax.err);
    CHECK(syntax.exit_code == 2);
    CHECK(contains(syntax.err, "syntax.json: line 3, column 1"));
    const Run missing = box.hab({"render", "--scene", "missing.json", "--out", "out.exr"});
    INFO(missing.err);
    CHECK(missing.exit_code == 2);
    CHECK(contains(missing.err, "missing.json: top level: cannot read"));
    CHECK_FALSE(fs::exists(box.path("out.exr")));
}

TEST_CASE("a scene of 81 920 triangles (scenes/dense-mesh.json) runs through render, master and sim") {
    const Sandbox box;
    const std::string scene = std::string(HAB_SOURCE_DIR) + "/scenes/dense-mesh.json";
    const std::vector<std::string> size = {"--scene", scene, "--width", "16", "--height", "16"};
    const auto with = [&](std::vector<std::string> args) {
        args.insert(args.begin() + 1, size.begin(), size.end());
        return args;
    };
    const Run render = box.hab(with({"render", "--spp", "4", "--levels", "1", "--shadow-resolution", "32", "--out",
                                     "render.exr"}));
    const Run master = box.hab(with({"master", "--spp", "16", "--out", "master.exr"}));
    const Run sim = box.hab(with({"sim", "--spp", "2", "--levels", "1", "--shadow-resolution", "32", "--out",
                                  "sim.exr"}));
    INFO(render.out << render.err << master.out << master.err << sim.out << sim.err);
    REQUIRE(render.exit_code == 0);
    REQUIRE(master.exit_code == 0);
    REQUIRE(sim.exit_code == 0);
    CHECK(contains(master.out, "vulkan validation messages: 0"));
    // Both estimate the same image: their means agree (4 and 16 spp over 256 pixels).
    const auto mean = [](const hab::Image& image) {
        double sum = 0.0;
        for (const hab::Rgb& p : image.pixels) sum += p[0] + p[1] + p[2];
        return sum / static_cast<double>(image.pixels.size());
    };
    const double m = mean(hab::read_exr(box.path("master.exr")));
    CHECK(m > 0.05);
    CHECK(std::abs(mean(hab::read_exr(box.path("render.exr"))) - m) < 0.15 * m);
    CHECK(std::abs(mean(hab::read_exr(box.path("sim.exr"))) - m) < 0.25 * m);
}

TEST_CASE("hab master --cache reuses a master only for the same scene content, size, sampler, seed, spp and splitting") {
    const Sandbox box;
    {
        std::ofstream out(box.path("box.json"));
        out << read_text(kCornellFile);  // names no mesh or texture: a copy works here
    }
    const std::vector<std::string> base = {"master", "--scene", "box.json", "--width", "10", "--height", "8",
                                           "--spp", "4", "--cache", "cache"};
    const auto run = [&](const std::vector<std::string>& extra, const std::string& out) {
        std::vector<std::string> args = base;
        args.insert(args.end(), extra.begin(), extra.end());
        args.insert(args.end(), {"--out", out});
        const Run r = box.hab(args);
        INFO(r.out << r.err);
        REQUIRE(r.exit_code == 0);
        return r;
    };
    const auto cached_files = [&] {
        size_t n = 0;
        for (const auto& entry : fs::directory_iterator(box.path("cache"))) n += entry.path().extension() == ".exr";
        return n;
    };
    const Run first = run({}, "a.exr");
    CHECK(contains(first.out, "cached: "));
    const Run again = run({}, "b.exr");
    CHECK(contains(again.out, "master: reused from the cache: "));
    CHECK_FALSE(contains(again.out, "vulkan passes"));  // nothing rendered
    CHECK(read_text(box.path("a.exr")) == read_text(box.path("b.exr")));
    CHECK(cached_files() == 1);

    // Every input that changes the image is a new key: nothing reused.
    const std::vector<std::vector<std::string>> changes = {
        {"--seed", "7"}, {"--sampler", "halton"}, {"--spp", "6"}, {"--width", "12"}, {"--splitting", "4"}};
    size_t expected = 1;
    for (const std::vector<std::string>& change : changes) {
        const Run r = run(change, "c.exr");
        CHECK_FALSE(contains(r.out, "reused"));
        CHECK(cached_files() == ++expected);
    }
    // The scene file edited in place (the light's radiance): the same path, a new key.
    std::string text = read_text(box.path("box.json"));
    const std::string radiance = "\"radiance\": [18.387, 13.9873, 6.75357]";
    REQUIRE(text.find(radiance) != std::string::npos);
    text.replace(text.find(radiance), radiance.size(), "\"radiance\": [18.387, 13.9873, 6.8]");
    {
        std::ofstream out(box.path("box.json"));
        out << text;
    }
    const Run edited = run({}, "d.exr");
    CHECK_FALSE(contains(edited.out, "reused"));
    CHECK(cached_files() == ++expected);
    CHECK(read_text(box.path("d.exr")) != read_text(box.path("a.exr")));

    // A file where the directory should be: a usage error, no output.
    { std::ofstream(box.path("not-a-dir")) << "x"; }
    const Run bad = box.hab({"master", "--width", "4", "--height", "4", "--spp", "1", "--cache", "not-a-dir", "--out",
                             "e.exr"});
    CHECK(bad.exit_code == 2);
    CHECK(contains(bad.err, "--cache"));
    CHECK_FALSE(fs::exists(box.path("e.exr")));
}

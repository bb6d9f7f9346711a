// `hab render --scene cornell` with every method and `hab master --scene cornell`, run as a
// user runs them (small sizes), with the validation layer on (HAB_VULKAN_VALIDATION=1): each
// run must report zero validation messages. Also `--device list` and bad devices.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/exr_io.hpp"
#include "hw_model/color.hpp"
#include "tests/hab_process.hpp"

namespace fs = std::filesystem;

namespace {

using hab::test::contains;
using hab::test::read_text;
using Run = hab::test::HabRun;

struct Sandbox : hab::test::ValidatedSandbox {
    Sandbox() : ValidatedSandbox("hab-vk-cli") {}
};

double mean_of(const hab::Image& image) {
    double sum = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            for (int c = 0; c < hab::kChannels; ++c) sum += image.at(x, y)[c];
        }
    }
    return sum / (3.0 * image.width * image.height);
}

}  // namespace

TEST_CASE("hab render --scene cornell works with every method, validation-clean") {
    const Sandbox box;
    const Run master = box.hab({"master", "--scene", "cornell", "--width", "32", "--height", "32", "--spp", "64",
                                "--out", "master.exr"});
    INFO("master:\n" << master.out << master.err);
    REQUIRE(master.exit_code == 0);
    CHECK(contains(master.out, "vulkan validation messages: 0"));
    CHECK(contains(master.out, "non-finite samples replaced by 0: 0"));
    const double master_mean = mean_of(hab::read_exr(box.path("master.exr")));
    CHECK(master_mean > 0.05);  // the lit box, not a black image

    for (const char* method : {"hierarchical", "accum", "independent", "adaptive"}) {
        const Run run = box.hab({"render", "--scene", "cornell", "--method", method, "--width", "32", "--height", "32",
                                 "--spp", "16", "--levels", "3", "--master", "master.exr", "--out", "out.exr"});
        INFO(method << ":\n" << run.out << run.err);
        REQUIRE(run.exit_code == 0);
        CHECK(run.err.empty());
        CHECK(contains(run.out, "scene: cornell"));
        CHECK(contains(run.out, "vulkan device: "));
        CHECK(contains(run.out, "vulkan validation messages: 0"));
        CHECK(contains(run.out, "RMSE vs MASTER: "));
        const hab::Image image = hab::read_exr(box.path("out.exr"));
        CHECK(image.width == 32);
        CHECK(image.height == 32);
        // Same scene, same light: the mean agrees with the master's within the noise of 16 spp.
        CHECK(std::abs(mean_of(image) - master_mean) < 0.15 * master_mean);
    }
}

TEST_CASE("hab render/master --splitting: k shadow cubes per pass, the same image in expectation") {
    const Sandbox box;
    const Run plain = box.hab({"render", "--scene", "cornell", "--method", "accum", "--width", "24", "--height", "24",
                               "--spp", "32", "--out", "plain.exr"});
    const Run split = box.hab({"render", "--scene", "cornell", "--method", "accum", "--splitting", "4", "--width",
                               "24", "--height", "24", "--spp", "32", "--out", "split.exr"});
    INFO(plain.out << plain.err << split.out << split.err);
    REQUIRE(plain.exit_code == 0);
    REQUIRE(split.exit_code == 0);
    CHECK(contains(plain.out, "vulkan passes: 32 (32 shadow cubes"));
    CHECK(contains(split.out, "vulkan passes: 32 (128 shadow cubes"));
    CHECK(contains(split.out, "vulkan validation messages: 0"));
    const double a = mean_of(hab::read_exr(box.path("plain.exr")));
    const double b = mean_of(hab::read_exr(box.path("split.exr")));
    CHECK(std::abs(a - b) < 0.01 * a);
    // The default: the image's larger side rounded up to a power of two, 64 to 4096.
    CHECK(contains(plain.out, "vulkan shadow cubes per light: 32 (faces of 64x64 texels)"));
    const Run wide = box.hab({"render", "--scene", "cornell", "--method", "accum", "--width", "130", "--height", "20",
                              "--spp", "1", "--out", "wide.exr"});
    CHECK(contains(wide.out, "vulkan shadow cubes per light: 1 (faces of 256x256 texels)"));
    using namespace std::string_literals;  // the attribute as OpenEXR stores it: name, type, size, value
    CHECK(read_text(box.path("wide.exr")).find("hab.shadow_resolution\0string\0\x03\0\0\0""256"s) != std::string::npos);

    // --shadow-resolution: the same passes with smaller faces, the same image within the shadow
    // maps' texel-sized bias, recorded in the file.
    const Run coarse = box.hab({"render", "--scene", "cornell", "--method", "accum", "--shadow-resolution", "16",
                                "--width", "24", "--height", "24", "--spp", "32", "--out", "coarse.exr"});
    INFO(coarse.out << coarse.err);
    REQUIRE(coarse.exit_code == 0);
    CHECK(contains(coarse.out, "vulkan shadow cubes per light: 32 (faces of 16x16 texels)"));
    CHECK(contains(coarse.out, "vulkan validation messages: 0"));
    const hab::Image plain_image = hab::read_exr(box.path("plain.exr"));
    const hab::Image coarse_image = hab::read_exr(box.path("coarse.exr"));
    size_t differ = 0;
    for (size_t k = 0; k < plain_image.pixels.size(); ++k) differ += plain_image.pixels[k] != coarse_image.pixels[k];
    CHECK(differ > 0);  // the option reached the renderer
    CHECK(std::abs(mean_of(coarse_image) - a) < 0.01 * a);
    CHECK(read_text(box.path("coarse.exr")).find("hab.shadow_resolution") != std::string::npos);

    const Run master = box.hab({"master", "--scene", "cornell", "--splitting", "2", "--width", "8", "--height", "8",
                                "--spp", "2", "--out", "m.exr"});
    CHECK(master.exit_code == 0);

    const Run analytic = box.hab({"render", "--scene", "softshadow", "--splitting", "4", "--out", "x.exr"});
    CHECK(analytic.exit_code == 2);
    CHECK(contains(analytic.err, "--splitting"));
    const Run too_many = box.hab({"render", "--scene", "cornell", "--splitting", "17", "--out", "y.exr"});
    CHECK(too_many.exit_code == 2);
    CHECK(contains(too_many.err, "1 to 16"));
}

TEST_CASE("hab sim --shadow-resolution: in the resolved configuration, its hash and the image's attributes") {
    const Sandbox box;
    const Run chosen = box.hab({"sim", "--scene", "cornell", "--width", "16", "--height", "16", "--spp", "2",
                                "--shadow-resolution", "32", "--stats", "a.json", "--out", "a.exr"});
    const Run by_default = box.hab({"sim", "--scene", "cornell", "--width", "16", "--height", "16", "--spp", "2",
                                    "--stats", "b.json", "--out", "b.exr"});
    INFO(chosen.out << chosen.err << by_default.out << by_default.err);
    REQUIRE(chosen.exit_code == 0);
    REQUIRE(by_default.exit_code == 0);
    const nlohmann::json a = nlohmann::json::parse(read_text(box.path("a.json")));
    const nlohmann::json b = nlohmann::json::parse(read_text(box.path("b.json")));
    CHECK(a["configuration"]["run"]["shadow_resolution"] == 32);
    CHECK(b["configuration"]["run"]["shadow_resolution"] == 64);  // 16 rounded up, at least 64
    CHECK(a["configuration_hash"] != b["configuration_hash"]);
    using namespace std::string_literals;
    CHECK(read_text(box.path("a.exr")).find("hab.shadow_resolution\0string\0\x02\0\0\0""32"s) != std::string::npos);
}

TEST_CASE("hab render/sim --coarse-shadow-resolution: smaller cubes for coarse levels, recorded, bad values refused") {
    const Sandbox box;
    // 128x128: R = 128; levels 4 (strides 16..1): N = 16 gives 16, 16, 32, 64 and 128 texels.
    const std::vector<std::string> base = {"render", "--scene", "cornell", "--width", "128", "--height", "128",
                                           "--spp", "2"};
    auto with = [&](std::vector<std::string> extra) {
        std::vector<std::string> args = base;
        args.insert(args.end(), extra.begin(), extra.end());
        return box.hab(args);
    };
    const Run coarse = with({"--coarse-shadow-resolution", "16", "--out", "c.exr", "--report", "c.json"});
    const Run off = with({"--coarse-shadow-resolution", "off", "--out", "o.exr", "--report", "o.json"});
    INFO(coarse.out << coarse.err << off.out << off.err);
    REQUIRE(coarse.exit_code == 0);
    REQUIRE(off.exit_code == 0);
    const nlohmann::json c = nlohmann::json::parse(read_text(box.path("c.json")));
    const nlohmann::json o = nlohmann::json::parse(read_text(box.path("o.json")));
    const nlohmann::json& per_resolution = c["renderer"]["shadow_cubes_per_resolution"];
    CHECK(per_resolution.contains("128"));
    CHECK(per_resolution.contains("16"));
    CHECK_FALSE(per_resolution.contains("8"));
    CHECK(o["renderer"]["shadow_cubes_per_resolution"].size() == 1);
    CHECK(o["renderer"]["shadow_cubes_per_resolution"].contains("128"));
    CHECK(c["renderer"]["shadow_cubes"] == o["renderer"]["shadow_cubes"]);  // the same passes, smaller cubes
    // The atlas holds one group's cubes at 128^2 faces (384 KiB a pass): 5 passes within the 2 MiB
    // of a group without coarse cubes, a submission's 16 with faces of 16 texels.
    const uint64_t cube_128 = uint64_t{6} * 128 * 128 * 4;
    CHECK(o["renderer"]["shadow_atlas_bytes"] == 5 * cube_128);
    CHECK(c["renderer"]["shadow_atlas_bytes"] == 16 * cube_128);
    CHECK(o["renderer"]["max_target_image_bytes"].get<uint64_t>() >= uint64_t{129} * 129 * 20);  // colour and depth
    CHECK(contains(coarse.out, "vulkan shadow cubes per face resolution: 128x128: "));
    CHECK(contains(coarse.out, "vulkan validation messages: 0"));
    using namespace std::string_literals;
    CHECK(read_text(box.path("c.exr")).find("hab.coarse_shadow_resolution\0string\0\x02\0\0\0""16"s) != std::string::npos);
    CHECK(read_text(box.path("o.exr")).find("hab.coarse_shadow_resolution") == std::string::npos);

    const Run sim = box.hab({"sim", "--scene", "cornell", "--width", "32", "--height", "32", "--spp", "2",
                             "--coarse-shadow-resolution", "32", "--stats", "s.json", "--out", "s.exr"});
    REQUIRE(sim.exit_code == 0);
    CHECK(nlohmann::json::parse(read_text(box.path("s.json")))["configuration"]["run"]["coarse_shadow_resolution"] == 32);

    for (const std::string& bad : {"0", "-3", "64x", "4097", "129"}) {
        const Run refused = with({"--coarse-shadow-resolution", bad, "--out", "bad.exr"});
        INFO(bad << ": " << refused.err);
        CHECK(refused.exit_code == 2);
        CHECK(contains(refused.err, "--coarse-shadow-resolution"));
        CHECK_FALSE(std::filesystem::exists(box.path("bad.exr")));
    }
    CHECK(contains(with({"--coarse-shadow-resolution", "129", "--out", "bad.exr"}).err, "exceeds the full-resolution level's 128"));
    const Run rays = with({"--method", "independent", "--coarse-shadow-resolution", "16", "--out", "bad.exr"});
    CHECK(rays.exit_code == 2);
    CHECK(contains(rays.err, "casts shadow rays"));
    const Run analytic = box.hab({"render", "--scene", "softshadow", "--coarse-shadow-resolution", "16", "--out", "bad.exr"});
    CHECK(analytic.exit_code == 2);
    CHECK(contains(analytic.err, "analytic scene"));
}

TEST_CASE("hab render/master --device: list, choose, refuse") {
    const Sandbox box;
    for (const char* command : {"render", "master"}) {
        const Run list = box.hab({command, "--scene", "cornell", "--device", "list"});
        INFO(list.out << list.err);
        CHECK(list.exit_code == 0);
        CHECK(contains(list.out, "device"));
        CHECK(contains(list.out, "1.3"));
    }
    const Run chosen = box.hab({"render", "--scene", "cornell", "--device", "0", "--method", "accum", "--spp", "1",
                                "--width", "8", "--height", "8", "--out", "d.exr"});
    INFO(chosen.out << chosen.err);
    CHECK(chosen.exit_code == 0);
    CHECK(contains(chosen.out, "device 0)"));

    const Run missing = box.hab({"render", "--scene", "cornell", "--device", "57", "--width", "8", "--height", "8",
                                 "--out", "e.exr"});
    CHECK(missing.exit_code == 1);
    CHECK(contains(missing.err, "device 57 does not exist"));
    CHECK_FALSE(fs::exists(box.path("e.exr")));

    const Run bad = box.hab({"render", "--scene", "cornell", "--device", "gpu", "--out", "f.exr"});
    CHECK(bad.exit_code == 2);
    CHECK(contains(bad.err, "--device"));

    const Run analytic = box.hab({"render", "--scene", "softshadow", "--device", "0", "--out", "g.exr"});
    CHECK(analytic.exit_code == 2);
    CHECK(contains(analytic.err, "rendered on the CPU"));
}

// `hab render --scene cornell` with every method and `hab master --scene cornell`, run as a
// user runs them (small sizes), with the validation layer on (HAB_VULKAN_VALIDATION=1): each
// run must report zero validation messages. Also `--device list` and bad devices.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cli/exr_io.hpp"
#include "hw_model/color.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

struct Run {
    int exit_code = -1;
    std::string out;
    std::string err;
};

std::string read_text(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Sandbox {
    fs::path root;
    Sandbox() {
        std::string pattern = (fs::temp_directory_path() / "hab-vk-cli-XXXXXX").string();
        REQUIRE(::mkdtemp(pattern.data()) != nullptr);
        root = pattern;
    }
    ~Sandbox() {
        std::error_code ignored;
        fs::remove_all(root, ignored);
    }
    Sandbox(const Sandbox&) = delete;
    Sandbox& operator=(const Sandbox&) = delete;

    Run hab(const std::vector<std::string>& args) const {
        std::vector<std::string> argv_strings = {HAB_EXE};
        argv_strings.insert(argv_strings.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& s : argv_strings) argv.push_back(s.data());
        argv.push_back(nullptr);
        std::vector<std::string> env_strings = {"HAB_VULKAN_VALIDATION=1"};
        for (char** e = environ; *e != nullptr; ++e) {
            if (std::string(*e).rfind("HAB_VULKAN_VALIDATION=", 0) != 0) env_strings.emplace_back(*e);
        }
        std::vector<char*> envp;
        for (std::string& s : env_strings) envp.push_back(s.data());
        envp.push_back(nullptr);

        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addchdir_np(&actions, root.c_str());
        posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
        posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, (root / "stdout").c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                         0644);
        posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, (root / "stderr").c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                         0644);
        pid_t pid = 0;
        const int spawned = posix_spawn(&pid, HAB_EXE, &actions, nullptr, argv.data(), envp.data());
        posix_spawn_file_actions_destroy(&actions);
        REQUIRE(spawned == 0);
        int status = 0;
        REQUIRE(::waitpid(pid, &status, 0) == pid);
        Run run;
        run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        run.out = read_text(root / "stdout");
        run.err = read_text(root / "stderr");
        return run;
    }
    std::string path(const std::string& name) const { return (root / name).string(); }
};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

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

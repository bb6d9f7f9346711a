// The `hab` binary, run as a user runs it: exit codes, messages, output files (and the absence
// of any on failure), determinism, the RMSE report and the progress line.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/exr_io.hpp"
#include "cli/progress.hpp"
#include "hw_model/image.hpp"
#include "hw_model/sampler.hpp"
#include "raster/function_renderer.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Run {
    int exit_code = -1;  // 128 + signal when the process did not exit
    std::string out;
    std::string err;
};

int wait_for(pid_t pid) {
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// A fresh directory per test: the command runs in work/, its stdout and stderr go to capture/,
// so that work/ holds exactly what hab (or the test) put there.
struct Sandbox {
    fs::path root;
    fs::path work;
    fs::path capture;

    Sandbox() {
        std::string pattern = (fs::temp_directory_path() / "hab-cli-XXXXXX").string();
        REQUIRE(::mkdtemp(pattern.data()) != nullptr);
        root = pattern;
        work = root / "work";
        capture = root / "capture";
        fs::create_directory(work);
        fs::create_directory(capture);
    }
    ~Sandbox() {
        std::error_code ignored;
        for (const auto& entry : fs::recursive_directory_iterator(root, ignored)) {
            fs::permissions(entry.path(), fs::perms::owner_all, fs::perm_options::add, ignored);
        }
        fs::remove_all(root, ignored);
    }
    Sandbox(const Sandbox&) = delete;
    Sandbox& operator=(const Sandbox&) = delete;

    std::string path(const std::string& name) const { return (work / name).string(); }

    // Starts hab with `args` in work/; stderr goes to `stderr_fd` when given, else to a file.
    pid_t spawn(const std::vector<std::string>& args, int stderr_fd = -1) const {
        std::vector<std::string> argv_strings = {HAB_EXE};
        argv_strings.insert(argv_strings.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& s : argv_strings) argv.push_back(s.data());
        argv.push_back(nullptr);

        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addchdir_np(&actions, work.c_str());
        posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
        posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, (capture / "stdout").c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (stderr_fd >= 0) {
            posix_spawn_file_actions_adddup2(&actions, stderr_fd, STDERR_FILENO);
        } else {
            posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, (capture / "stderr").c_str(),
                                             O_WRONLY | O_CREAT | O_TRUNC, 0644);
        }
        pid_t pid = 0;
        const int spawned = posix_spawn(&pid, HAB_EXE, &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        REQUIRE(spawned == 0);
        return pid;
    }

    Run hab(const std::vector<std::string>& args) const {
        Run run;
        run.exit_code = wait_for(spawn(args));
        run.out = read_text(capture / "stdout");
        run.err = read_text(capture / "stderr");
        return run;
    }

    std::set<std::string> entries() const {
        std::set<std::string> names;
        for (const auto& entry : fs::directory_iterator(work)) names.insert(entry.path().filename().string());
        return names;
    }
};

std::string describe(const std::vector<std::string>& args) {
    std::string text = "hab";
    for (const std::string& a : args) text += " " + a;
    return text;
}

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

const std::vector<std::string> kTinyRender = {"render", "--scene", "softshadow", "--width", "17", "--height", "9", "--spp", "2", "--out", "out.exr"};
const std::vector<std::string> kTinyMaster = {"master", "--scene", "softshadow", "--width", "17", "--height", "9", "--spp", "4", "--out", "m.exr"};

// What every bad-argument sandbox holds before hab runs.
const std::set<std::string> kPrepared = {"a-directory", "corrupt.exr", "small.exr", "read-only"};

void prepare(const Sandbox& box) {
    fs::create_directory(box.work / "a-directory");
    std::ofstream(box.path("corrupt.exr")) << "not an EXR file\n";
    hab::write_exr(box.path("small.exr"), hab::Image(5, 5));
    fs::create_directory(box.work / "read-only");
    fs::permissions(box.work / "read-only", fs::perms::owner_read | fs::perms::owner_exec);
}

// Root may write into a mode-0555 directory; /sys refuses new files to everyone.
std::string read_only_out() { return ::geteuid() == 0 ? "/sys/hab-out.exr" : "read-only/out.exr"; }

struct BadCase {
    std::vector<std::string> args;
    int exit_code;
    std::vector<std::string> message_parts;  // each must appear in the error message
};

void check_bad_case(const BadCase& bad) {
    Sandbox box;
    prepare(box);
    const Run run = box.hab(bad.args);
    INFO(describe(bad.args) << "\nstdout:\n" << run.out << "stderr:\n" << run.err);
    CHECK(run.exit_code == bad.exit_code);
    for (const std::string& part : bad.message_parts) CHECK(contains(run.err, part));
    CHECK(run.err.rfind("hab", 0) == 0);                           // "hab …: error: …"
    CHECK(contains(run.err, ": error: "));
    CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);  // one line
    CHECK_FALSE(contains(run.out, "wrote"));
    CHECK(box.entries() == kPrepared);  // no output file, no *.tmp-* file
    CHECK(fs::is_empty(box.work / "a-directory"));
    CHECK(fs::is_empty(box.work / "read-only"));
    if (::geteuid() == 0) CHECK_FALSE(fs::exists("/sys/hab-out.exr"));
}

std::string output_line(const std::string& output, const std::string& key) {
    std::istringstream lines(output);
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind(key, 0) == 0) return line.substr(key.size());
    }
    FAIL("no line starting with '" << key << "' in:\n" << output);
    return {};
}

std::string attribute(const std::string& path, const std::string& key) {
    for (const auto& [name, value] : hab::read_exr_attributes(path)) {
        if (name == key) return value;
    }
    FAIL("no attribute hab." << key << " in " << path);
    return {};
}

}  // namespace

TEST_CASE("bad render arguments: exit code 2, a message naming the option, no file") {
    const std::vector<BadCase> cases = {
        {{"--spp", "-1"}, 2, {"--spp", "-1"}},
        {{"--spp", "0"}, 2, {"--spp"}},
        {{"--spp", "nan"}, 2, {"--spp", "nan"}},
        {{"--spp", "inf"}, 2, {"--spp"}},
        {{"--spp", "many"}, 2, {"--spp", "many"}},
        {{"--alpha", "-0.5"}, 2, {"--alpha", "-0.5"}},
        {{"--alpha", "nan"}, 2, {"--alpha"}},
        {{"--nfail", "-1"}, 2, {"--nfail", "-1"}},
        {{"--scene", "teapot"}, 2, {"--scene", "teapot", "softshadow", "scanline"}},
        {{"--method", "magic"}, 2, {"--method", "magic", "hierarchical", "accum"}},
        {{"--sampler", "dice"}, 2, {"--sampler", "dice", "sobol"}},
        {{"--width", "0"}, 2, {"--width", "0"}},
        {{"--width", "-4"}, 2, {"--width", "-4"}},
        {{"--height", "0"}, 2, {"--height"}},
        {{"--height", "-1"}, 2, {"--height", "-1"}},
        {{"--levels", "-1"}, 2, {"--levels"}},
        {{"--levels", "25"}, 2, {"--levels"}},
        {{"--lmax", "0"}, 2, {"--lmax"}},
        {{"--t1-scale", "-1"}, 2, {"--t1-scale"}},
        {{"--precision", "fp16"}, 2, {"--precision", "fp16"}},
        {{"--seed", "-1"}, 2, {"--seed"}},
        {{"--thresholds", "0.4,0.3"}, 2, {"--thresholds", "fewer than three"}},
        {{"--thresholds", "0.4,0.3,0.6,1"}, 2, {"--thresholds", "more than three"}},
        {{"--thresholds", "0.4,,0.6"}, 2, {"--thresholds"}},
        {{"--thresholds", "a,b,c"}, 2, {"--thresholds", "'a'"}},
        {{"--thresholds", "0.4,-0.3,0.6"}, 2, {"--thresholds", "-0.3"}},
        {{"--thresholds", "nan,1,1"}, 2, {"--thresholds", "nan"}},
        {{"--thresholds", "1,2,3x"}, 2, {"--thresholds", "3x"}},
        {{"--method", "accum", "--spp", "2.5"}, 2, {"--spp", "2.5", "whole"}},
        {{"--method", "independent", "--spp", "1.5"}, 2, {"--spp", "whole"}},
        {{"--method", "adaptive", "--spp", "3.25"}, 2, {"--spp", "whole"}},
        {{"--bogus"}, 2, {"--bogus"}},
        {{"--out", "no-such-dir/out.exr"}, 1, {"--out", "no-such-dir", "does not exist"}},
        {{"--out", read_only_out()}, 1, {"--out", read_only_out(), "cannot create"}},
        {{"--out", "a-directory"}, 1, {"--out", "a-directory", "is a directory"}},
        {{"--out", "corrupt.exr/out.exr"}, 1, {"--out", "not a directory"}},
        {{"--master", "missing.exr"}, 1, {"--master", "missing.exr", "does not exist"}},
        {{"--master", "corrupt.exr"}, 1, {"--master", "corrupt.exr", "not an OpenEXR file"}},
        {{"--master", "a-directory"}, 1, {"--master", "a-directory"}},
        {{"--master", "small.exr"}, 1, {"--master", "small.exr", "5x5", "17x9"}},
        // The golden model's own std::invalid_argument: reported, exit code 1, no crash.
        {{"--spp", "0.001"}, 1, {"hab render: error: ", "N_0 = 0"}},
    };
    for (const BadCase& bad : cases) check_bad_case({concat(kTinyRender, bad.args), bad.exit_code, bad.message_parts});
}

TEST_CASE("bad master arguments: exit code 2 (1 for the file system), a message, no file") {
    const std::vector<BadCase> cases = {
        {{"--spp", "0"}, 2, {"--spp"}},
        {{"--spp", "-3"}, 2, {"--spp", "-3"}},
        {{"--spp", "2.5"}, 2, {"--spp", "whole"}},
        {{"--spp", "nan"}, 2, {"--spp"}},
        {{"--scene", "teapot"}, 2, {"--scene", "teapot", "softshadow"}},
        {{"--sampler", "dice"}, 2, {"--sampler", "dice"}},
        {{"--width", "0"}, 2, {"--width"}},
        {{"--height", "-2"}, 2, {"--height"}},
        {{"--method", "accum"}, 2, {"--method"}},  // master has no --method
        {{"--out", "no-such-dir/m.exr"}, 1, {"--out", "no-such-dir"}},
        {{"--out", "a-directory"}, 1, {"--out", "is a directory"}},
        {{"--out", read_only_out()}, 1, {"--out", "cannot create"}},
    };
    for (const BadCase& bad : cases) check_bad_case({concat(kTinyMaster, bad.args), bad.exit_code, bad.message_parts});
}

TEST_CASE("no command, an unknown command, or an option before the command: exit code 2") {
    check_bad_case({{}, 2, {"subcommand"}});
    check_bad_case({{"paint"}, 2, {"paint"}});
    check_bad_case({{"scenes", "--width", "3"}, 2, {"--width"}});
}

TEST_CASE("help of every command, `hab scenes` and the version exit 0") {
    Sandbox box;
    for (const std::string command : {"render", "master"}) {
        const Run run = box.hab({command, "--help"});
        INFO(run.out << run.err);
        CHECK(run.exit_code == 0);
        CHECK(contains(run.out, "--spp"));
        CHECK(contains(run.out, "--out"));
        CHECK(contains(run.out, "--seed"));
    }
    const Run render_help = box.hab({"render", "--help"});
    for (const char* option : {"--scene", "--method", "--alpha", "--levels", "--nfail", "--thresholds", "--t1-scale",
                               "--t2-scale", "--propagate-localization", "--lmax", "--sampler", "--width", "--height",
                               "--master", "--precision"}) {
        CHECK(contains(render_help.out, option));
    }
    const Run top = box.hab({"--help"});
    CHECK(top.exit_code == 0);
    for (const char* command : {"render", "master", "scenes"}) CHECK(contains(top.out, command));

    const Run scenes = box.hab({"scenes"});
    CHECK(scenes.exit_code == 0);
    for (const hab::AnalyticSceneEntry& entry : hab::analytic_scenes()) {
        CHECK(contains(scenes.out, entry.info.name));
        CHECK(contains(scenes.out, std::to_string(entry.info.default_width) + "x" +
                                       std::to_string(entry.info.default_height)));
    }
    CHECK(box.hab({"scenes", "--help"}).exit_code == 0);
    // Scene files given: read, checked and described after the built-in scenes.
    const std::string dof = (std::filesystem::path(HAB_SOURCE_DIR) / "scenes" / "cornell-dof.json").string();
    const Run with_file = box.hab({"scenes", dof});
    CHECK(with_file.exit_code == 0);
    CHECK(contains(with_file.out, dof));
    CHECK(contains(with_file.out, "thin lens"));
    CHECK(contains(with_file.out, "256x256          6"));  // 2 pixel + 2 light + 2 lens dimensions

    const Run version = box.hab({"--version"});
    CHECK(version.exit_code == 0);
    CHECK(contains(version.out, hab::cli::kHabVersion));
    CHECK(box.entries().empty());
}

TEST_CASE("hab --version names the version and the commit it was built from") {
    Sandbox box;
    const Run version = box.hab({"--version"});
    REQUIRE(version.exit_code == 0);
    std::smatch match;
    const std::string out = version.out;
    REQUIRE(std::regex_search(out, match, std::regex(R"(^hab ([0-9.]+) \(commit ([0-9a-f]{12}(-dirty)?|unknown)\)\n$)")));
    CHECK(match[1].str() == hab::cli::kHabVersion);
    const std::string git = "git -c safe.directory='*' -C '" + std::string(HAB_SOURCE_DIR) + "' ";
    if (std::system((git + "rev-parse HEAD > /dev/null 2>&1").c_str()) == 0) {
        // A checkout: the hash is one of its commits (a wrong hash fails here).
        REQUIRE(match[2].str() != "unknown");
        CHECK(std::system((git + "cat-file -e " + match[2].str().substr(0, 12) + "^{commit}").c_str()) == 0);
    } else {
        CHECK(match[2].str() == "unknown");  // built outside a git checkout
    }
}

TEST_CASE("hab's version is the project's version in CMakeLists.txt") {
    const std::string cmake = read_text(fs::path(HAB_SOURCE_DIR) / "CMakeLists.txt");
    std::smatch match;
    REQUIRE(std::regex_search(cmake, match, std::regex(R"(project\(hab VERSION ([0-9.]+))")));
    CHECK(match[1].str() == hab::cli::kHabVersion);
}

TEST_CASE("a tiny render of every method writes a readable EXR of the right size and reports spp and shares") {
    for (const std::string method : {"hierarchical", "accum", "independent", "adaptive"}) {
        Sandbox box;
        const Run run = box.hab(concat(kTinyRender, {"--method", method}));
        INFO(method << "\nstdout:\n" << run.out << "stderr:\n" << run.err);
        REQUIRE(run.exit_code == 0);
        CHECK(run.err.empty());  // stderr is no terminal: no progress line
        CHECK(box.entries() == std::set<std::string>{"out.exr"});
        const hab::Image image = hab::read_exr(box.path("out.exr"));
        CHECK(image.width == 17);
        CHECK(image.height == 9);
        for (const hab::Rgb& pixel : image.pixels) REQUIRE(hab::all_finite(pixel));

        CHECK(output_line(run.out, "scene: ") == "softshadow");
        CHECK(output_line(run.out, "spp requested: ") == "2");
        const double spp_shaded = std::stod(output_line(run.out, "spp shaded: "));
        CHECK(spp_shaded > 0.0);
        CHECK(contains(output_line(run.out, "method: "), method));
        CHECK(contains(output_line(run.out, "sampler: "), "sobol, seed 1"));
        CHECK_FALSE(output_line(run.out, "wall time: ").empty());
        CHECK(output_line(run.out, "wrote: ") == "out.exr");
        if (method == "hierarchical") {
            CHECK(contains(output_line(run.out, "size: "), "17x9 (padded 17x17, levels 4)"));
            CHECK_FALSE(output_line(run.out, "N_l (levels 0..4):").empty());
            const std::string shares = output_line(run.out, "points (289 padded): ");
            for (const char* flag : {"BASE", "HIERARCHICAL", "LOCAL", "FAILSAFE", "INTERPOLATED"}) {
                CHECK(contains(shares, std::string(flag) + " "));
            }
            CHECK(contains(shares, "%"));
            CHECK(contains(output_line(run.out, "localization reasons (points): "), "inherent contrast"));
            CHECK(attribute(box.path("out.exr"), "levels") == "4");
            // The defaults: criterion 4 and demodulation on, N_fail = 4N (cli/commands.hpp)
            CHECK(attribute(box.path("out.exr"), "nfail") == "8");
            CHECK(attribute(box.path("out.exr"), "alpha") == "0.3");
            CHECK(attribute(box.path("out.exr"), "geometry_criterion") == "on");
            CHECK(attribute(box.path("out.exr"), "demodulate") == "on");
            CHECK_FALSE(output_line(run.out, "primary spp: ").empty());
            // --paper: the paper's method, N_fail = max(1, round(spp)), neither switch
            const Run paper = box.hab(concat(kTinyRender, {"--method", method, "--paper", "--out", "paper.exr"}));
            REQUIRE(paper.exit_code == 0);
            CHECK(attribute(box.path("paper.exr"), "nfail") == "2");
            CHECK(attribute(box.path("paper.exr"), "alpha") == "0.3");
            for (const auto& [name, value] : hab::read_exr_attributes(box.path("paper.exr"))) {
                CHECK(name != "geometry_criterion");
                CHECK(name != "demodulate");
            }
            CHECK_FALSE(contains(paper.out, "primary spp: "));
        } else {
            CHECK(spp_shaded == 2.0);
        }
        const std::string out = box.path("out.exr");
        CHECK(attribute(out, "scene") == "softshadow");
        CHECK(attribute(out, "method") == method);
        CHECK(attribute(out, "spp_requested") == "2");
        CHECK(std::stod(attribute(out, "spp_shaded")) == spp_shaded);
        CHECK(attribute(out, "sampler") == "sobol");
        CHECK(attribute(out, "seed") == "1");
        CHECK(attribute(out, "width") == "17");
        CHECK(attribute(out, "height") == "9");
        CHECK(attribute(out, "version") == hab::cli::kHabVersion);
        if (method == "hierarchical" || method == "adaptive") CHECK(attribute(out, "thresholds") == "0.4,0.3,0.6");
    }
}

TEST_CASE("render options reach the model: samplers, fp32, propagation, infinite thresholds, fractional spp") {
    const std::vector<std::vector<std::string>> variants = {
        {"--sampler", "random"},
        {"--sampler", "halton"},
        {"--precision", "fp32"},
        {"--propagate-localization", "--nfail", "3"},
        {"--thresholds", "inf,inf,inf"},
        {"--spp", "3.5", "--alpha", "0", "--levels", "2"},
        {"--levels", "0"},
    };
    for (const auto& variant : variants) {
        Sandbox box;
        const Run run = box.hab(concat(kTinyRender, variant));
        INFO(describe(variant) << "\n" << run.out << run.err);
        REQUIRE(run.exit_code == 0);
        const hab::Image image = hab::read_exr(box.path("out.exr"));
        CHECK(image.width == 17);
        CHECK(image.height == 9);
    }
    // Infinite thresholds switch the radiance criteria off: with the paper's method nothing
    // localizes, by default only the geometry criterion does.
    Sandbox box;
    const Run paper = box.hab(concat(kTinyRender, {"--thresholds", "inf,inf,inf", "--paper"}));
    CHECK(contains(output_line(paper.out, "points (289 padded): "), "LOCAL 0.00% (0)"));
    const Run run = box.hab(concat(kTinyRender, {"--thresholds", "inf,inf,inf"}));
    CHECK(contains(output_line(run.out, "localization reasons (points): "), "candidate contrast 0, inherent contrast 0"));
    CHECK_FALSE(contains(output_line(run.out, "localization reasons (points): "), "geometry 0"));
}

TEST_CASE("the surface predictor switch reaches the model, the report and the EXR, on by default") {
    Sandbox box;
    for (const std::vector<std::string>& off_args : {std::vector<std::string>{"--no-surface-predictor"},
                                                     std::vector<std::string>{"--paper"},
                                                     std::vector<std::string>{"--no-geometry-criterion"}}) {
        const Run off = box.hab(concat(kTinyRender, concat(off_args, {"--out", "off.exr"})));
        INFO(describe(off_args) << "\n" << off.out << off.err);
        REQUIRE(off.exit_code == 0);
        CHECK_FALSE(contains(off.out, "surface predictor"));
        for (const auto& [name, value] : hab::read_exr_attributes(box.path("off.exr"))) CHECK(name != "surface_predictor");
    }
    for (const std::vector<std::string>& on_args :
         {std::vector<std::string>{}, std::vector<std::string>{"--surface-predictor"},
          std::vector<std::string>{"--paper", "--geometry-criterion", "--surface-predictor"}}) {
        const Run on = box.hab(concat(kTinyRender, concat(on_args, {"--out", "on.exr", "--report", "on.json"})));
        INFO(describe(on_args) << "\n" << on.out << on.err);
        REQUIRE(on.exit_code == 0);
        CHECK(contains(output_line(on.out, "geometry criterion: on"), "surface predictor"));
        CHECK_FALSE(output_line(on.out, "surface predictor: ").empty());
        CHECK(attribute(box.path("on.exr"), "surface_predictor") == "on");
        CHECK(contains(read_text(box.path("on.json")), "\"surface_predicted_points\""));
    }
}

TEST_CASE("the level-samples option reaches the model, the report and the EXR, pow2 by default") {
    Sandbox box;
    const auto n_per_level = [](const Run& run) {
        std::istringstream in(output_line(run.out, "N_l (levels 0..4): "));
        std::vector<uint32_t> n;
        for (uint32_t v = 0; in >> v;) n.push_back(v);
        return n;
    };
    const Run formula = box.hab(concat(kTinyRender, {"--spp", "13", "--level-samples", "formula", "--out", "f.exr",
                                                     "--report", "f.json"}));
    REQUIRE(formula.exit_code == 0);
    for (const auto& [name, value] : hab::read_exr_attributes(box.path("f.exr"))) CHECK(name != "level_samples");
    CHECK_FALSE(contains(read_text(box.path("f.json")), "level_samples"));
    const std::vector<uint32_t> n_formula = n_per_level(formula);
    REQUIRE(n_formula.size() == 5);
    for (const std::vector<std::string>& args : {std::vector<std::string>{}, std::vector<std::string>{"--level-samples", "pow2"}}) {
        const Run pow2 = box.hab(concat(kTinyRender, concat({"--spp", "13", "--out", "p.exr", "--report", "p.json"}, args)));
        INFO(describe(args) << "\n" << formula.out << pow2.out << pow2.err);
        REQUIRE(pow2.exit_code == 0);
        CHECK(attribute(box.path("p.exr"), "level_samples") == "pow2");
        CHECK(contains(read_text(box.path("p.json")), "\"level_samples\": \"pow2\""));
        const std::vector<uint32_t> n_pow2 = n_per_level(pow2);
        REQUIRE(n_pow2.size() == 5);
        for (size_t l = 0; l < 5; ++l) CHECK(n_pow2[l] == std::bit_floor(n_formula[l]));
    }
    // The paper's method, and m = 0 (the accumulation buffer on the hierarchy), keep §3's N_l.
    const Run paper = box.hab(concat(kTinyRender, {"--spp", "13", "--paper", "--out", "paper.exr"}));
    REQUIRE(paper.exit_code == 0);
    CHECK(n_per_level(paper) == n_formula);
    const Run flat = box.hab(concat(kTinyRender, {"--spp", "13", "--levels", "0", "--out", "flat.exr"}));
    REQUIRE(flat.exit_code == 0);
    CHECK(output_line(flat.out, "N_l (levels 0..0): ") == "13");
}

TEST_CASE("the shared-zeros switch reaches the model, the report and the EXR, on by default with levels") {
    Sandbox box;
    for (const std::vector<std::string>& off_args : {std::vector<std::string>{"--no-shared-zeros"},
                                                     std::vector<std::string>{"--paper"},
                                                     std::vector<std::string>{"--levels", "0"}}) {
        const Run off = box.hab(concat(kTinyRender, concat(off_args, {"--out", "off.exr", "--report", "off.json"})));
        INFO(describe(off_args) << "\n" << off.out << off.err);
        REQUIRE(off.exit_code == 0);
        CHECK_FALSE(contains(off.out, "shared zeros:"));
        for (const auto& [name, value] : hab::read_exr_attributes(box.path("off.exr"))) CHECK(name != "shared_zeros");
        CHECK_FALSE(contains(read_text(box.path("off.json")), "zeros"));
    }
    for (const std::vector<std::string>& on_args :
         {std::vector<std::string>{}, std::vector<std::string>{"--shared-zeros"},
          std::vector<std::string>{"--paper", "--shared-zeros"}}) {
        const Run on = box.hab(concat(kTinyRender, concat(on_args, {"--out", "on.exr", "--report", "on.json"})));
        INFO(describe(on_args) << "\n" << on.out << on.err);
        REQUIRE(on.exit_code == 0);
        CHECK_FALSE(output_line(on.out, "shared zeros: criterion 3 set aside on ").empty());
        CHECK(attribute(box.path("on.exr"), "shared_zeros") == "on");
        CHECK(contains(read_text(box.path("on.json")), "\"shared_zeros\": true"));
        CHECK(contains(read_text(box.path("on.json")), "\"zeros_exempted_points\""));
    }
    const Run both = box.hab(concat(kTinyRender, {"--shared-zeros", "--no-shared-zeros", "--out", "both.exr"}));
    CHECK(both.exit_code != 0);
    CHECK(contains(both.err, "--shared-zeros and --no-shared-zeros"));
}

TEST_CASE("emitter-edge samples reach the model, the report and the EXR, 256 by default, and hab sim equals hab render") {
    Sandbox box;
    // The hierarchy's default: 256 (it demodulates); off wherever it does not, for accum and
    // when given off.
    const Run defaults = box.hab(concat(kTinyRender, {"--out", "default.exr", "--report", "default.json"}));
    INFO(defaults.out << defaults.err);
    REQUIRE(defaults.exit_code == 0);
    CHECK(attribute(box.path("default.exr"), "emitter_edge_samples") == "256");
    CHECK(contains(defaults.out, "emitter-edge samples: 256"));
    CHECK(contains(read_text(box.path("default.json")), "emitter_edge"));
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"--emitter-edge-samples", "off"}, std::vector<std::string>{"--paper"},
          std::vector<std::string>{"--no-demodulate"}, std::vector<std::string>{"--levels", "0"},
          std::vector<std::string>{"--method", "accum"}}) {
        const Run off = box.hab(concat(kTinyRender, concat(args, {"--out", "off.exr", "--report", "off.json"})));
        INFO(describe(args) << "\n" << off.out << off.err);
        REQUIRE(off.exit_code == 0);
        for (const auto& [name, value] : hab::read_exr_attributes(box.path("off.exr"))) CHECK(name != "emitter_edge_samples");
        CHECK_FALSE(contains(read_text(box.path("off.json")), "emitter_edge"));
        CHECK_FALSE(contains(off.out, "emitter-edge samples"));
    }
    for (const std::string& method : {std::string("hierarchical"), std::string("accum")}) {
        const Run on = box.hab(concat(kTinyRender, {"--method", method, "--emitter-edge-samples", "64", "--out", "on.exr",
                                                    "--report", "on.json"}));
        INFO(method << "\n" << on.out << on.err);
        REQUIRE(on.exit_code == 0);
        CHECK(attribute(box.path("on.exr"), "emitter_edge_samples") == "64");
        CHECK((contains(on.out, "emitter-edge samples 64") || contains(on.out, "emitter-edge samples: 64")));
    }
    const Run multiple = box.hab(concat(kTinyRender, {"--emitter-edge-samples", "16x", "--out", "m.exr"}));  // spp 2
    REQUIRE(multiple.exit_code == 0);
    CHECK(attribute(box.path("m.exr"), "emitter_edge_samples") == "32");
    // The controller models them: hab sim's image equals hab render --precision fp32's.
    const std::vector<std::string> cornell = {"--width", "40", "--height", "32", "--levels", "3", "--spp", "4",
                                              "--emitter-edge-samples", "64"};
    const Run sim = box.hab(concat(concat({"sim"}, cornell), {"--out", "sim.exr", "--report", "sim.json"}));
    INFO(sim.out << sim.err);
    REQUIRE(sim.exit_code == 0);
    const Run render = box.hab(concat(concat({"render"}, cornell), {"--precision", "fp32", "--out", "render.exr"}));
    REQUIRE(render.exit_code == 0);
    CHECK(hab::read_exr(box.path("sim.exr")) == hab::read_exr(box.path("render.exr")));
    CHECK(contains(read_text(box.path("sim.json")), "\"emitter_edge_pixels\""));
}

TEST_CASE("the default N_g: 16 with the surface predictor, else 4") {
    Sandbox box;
    const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
        {{"--spp", "2"}, "16"},
        {{"--spp", "40"}, "16"},
        {{"--spp", "2", "--no-surface-predictor"}, "4"},
        {{"--spp", "40", "--primary-spp", "3"}, "3"},
        {{"--spp", "12", "--primary-spp", "1x"}, "12"},
    };
    for (const auto& [args, expected] : cases) {
        const Run run = box.hab(concat(kTinyRender, concat(args, {"--out", "ng.exr"})));
        INFO(describe(args) << "\n" << run.out << run.err);
        REQUIRE(run.exit_code == 0);
        CHECK(attribute(box.path("ng.exr"), "primary_spp") == expected);
    }
}

TEST_CASE("defaults: the scene's size, hab-render.exr and hab-master.exr in the working directory") {
    Sandbox box;
    const Run render = box.hab({"render", "--scene", "scanline", "--spp", "1"});
    INFO(render.out << render.err);
    REQUIRE(render.exit_code == 0);
    const hab::SceneInfo& scanline = hab::find_analytic_scene("scanline").info;
    const hab::Image image = hab::read_exr(box.path("hab-render.exr"));
    CHECK(image.width == scanline.default_width);
    CHECK(image.height == scanline.default_height);
    CHECK(contains(render.out, "method: hierarchical (fp64, alpha 0.3, nfail 4,"));  // N_fail = 4N
    CHECK(contains(render.out, "geometry criterion: on"));
    CHECK(contains(render.out, "demodulated: on"));

    const Run master = box.hab({"master", "--scene", "scanline", "--spp", "2"});
    REQUIRE(master.exit_code == 0);
    CHECK(hab::read_exr(box.path("hab-master.exr")).width == scanline.default_width);
    CHECK(attribute(box.path("hab-master.exr"), "seed") == "1000003");
    CHECK(box.entries() == std::set<std::string>{"hab-master.exr", "hab-render.exr"});

    // Without --scene: Mitsuba 3's Cornell box (issue 3), rendered by Vulkan.
    const Run cornell = box.hab({"render", "--width", "8", "--height", "8", "--spp", "1", "--out", "cornell.exr"});
    INFO(cornell.out << cornell.err);
    REQUIRE(cornell.exit_code == 0);
    CHECK(output_line(cornell.out, "scene: ") == "cornell");
    CHECK(attribute(box.path("cornell.exr"), "scene") == "cornell");
}

TEST_CASE("the same seed gives byte-identical files, another seed different pixels") {
    for (const std::string method : {"hierarchical", "accum"}) {
        Sandbox box;
        const auto args = concat(kTinyRender, {"--method", method, "--spp", "4"});
        REQUIRE(box.hab(concat(args, {"--seed", "7", "--out", "a.exr"})).exit_code == 0);
        REQUIRE(box.hab(concat(args, {"--seed", "7", "--out", "b.exr"})).exit_code == 0);
        REQUIRE(box.hab(concat(args, {"--seed", "8", "--out", "c.exr"})).exit_code == 0);
        INFO(method);
        CHECK(read_text(box.path("a.exr")) == read_text(box.path("b.exr")));
        CHECK_FALSE(hab::read_exr(box.path("a.exr")) == hab::read_exr(box.path("c.exr")));
    }
}

TEST_CASE("render with a master prints the RMSE that hab::rmse gives for the two files") {
    Sandbox box;
    const Run master = box.hab({"master", "--width", "17", "--height", "9", "--spp", "64", "--out", "master.exr"});
    INFO(master.out << master.err);
    REQUIRE(master.exit_code == 0);
    for (const std::string method : {"hierarchical", "accum"}) {
        const Run run = box.hab(concat(kTinyRender, {"--method", method, "--master", "master.exr"}));
        INFO(run.out << run.err);
        REQUIRE(run.exit_code == 0);
        const double printed = std::stod(output_line(run.out, "RMSE vs MASTER: "));
        CHECK(std::isfinite(printed));
        CHECK(printed > 0.0);
        const double computed = hab::rmse(hab::read_exr(box.path("out.exr")), hab::read_exr(box.path("master.exr")));
        CHECK(printed == Approx(computed).epsilon(1e-12));
    }
}

TEST_CASE("a progress line is drawn on stderr only when it is a terminal") {
    Sandbox box;
    const std::vector<std::string> args = {"master", "--width", "64", "--height", "32", "--spp", "64", "--out", "m.exr"};

    const Run quiet = box.hab(args);
    REQUIRE(quiet.exit_code == 0);
    CHECK(quiet.err.empty());
    fs::rename(box.work / "m.exr", box.work / "quiet.exr");

    int terminal = -1;
    int terminal_side = -1;
    REQUIRE(::openpty(&terminal, &terminal_side, nullptr, nullptr, nullptr) == 0);
    ::fcntl(terminal, F_SETFD, FD_CLOEXEC);
    ::fcntl(terminal, F_SETFL, O_NONBLOCK);
    const pid_t pid = box.spawn(args, terminal_side);
    // Read while hab runs so that it never blocks on a full terminal buffer; keep our copy of
    // the terminal side open until the end so that what hab wrote stays readable.
    std::string shown;
    int status = 0;
    bool exited = false;
    while (!exited) {
        pollfd ready{terminal, POLLIN, 0};
        ::poll(&ready, 1, 50);
        exited = ::waitpid(pid, &status, WNOHANG) == pid;
        char buffer[4096];
        for (ssize_t n; (n = ::read(terminal, buffer, sizeof buffer)) > 0;) shown.append(buffer, static_cast<size_t>(n));
    }
    ::close(terminal_side);
    ::close(terminal);
    INFO(shown);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK(contains(shown, "\rhab master: "));
    CHECK(contains(shown, "100.0% (131072 of ~131072 samples, pass 1)"));
    // Drawing splits the pass into chunks; the pixels must not notice.
    CHECK(read_text(box.path("m.exr")) == read_text(box.path("quiet.exr")));
}

namespace {

// Records the pixel count of every request it forwards.
class PixelCountingRenderer : public hab::Renderer {
public:
    explicit PixelCountingRenderer(hab::Renderer& inner) : inner_(inner) {}
    const hab::SceneInfo& scene() const override { return inner_.scene(); }
    void shade(const hab::Lattice& lattice, const hab::ShadeRequest& request, hab::ShadeResult& out) override {
        inner_.shade(lattice, request, out);
        forwarded.push_back(out.pixels.size());
    }
    std::vector<size_t> forwarded;

private:
    hab::Renderer& inner_;
};

}  // namespace

TEST_CASE("ProgressRenderer forwards requests unchanged, in chunks while drawing, and counts samples") {
    hab::SceneInfo info;
    info.name = "test";
    info.sample_dimensions = 2;
    const std::shared_ptr<const hab::Sampler> sampler = hab::make_sampler(hab::SamplerKind::random, 5, 2);
    hab::FunctionRenderer direct(info, sampler, [](const hab::SampleContext& s) {
        const float value = static_cast<float>(s.film_x * 0.001 + s.film_y * 0.01 + s.sample_index);
        return hab::ShadedSample{hab::Rgb{{value, value * 2.0f, -value}}, static_cast<float>(s.film_x)};
    });
    const hab::Lattice lattice(300, 260, 2);  // big enough for several chunks

    const std::vector<hab::ShadeRequest> requests = {
        {0, 3, hab::PixelSet::lattice_level(2), hab::SampleStream::shared},
        {2, 3, hab::PixelSet::lattice_level(1), hab::SampleStream::per_pixel},
        {1, 4, hab::PixelSet::list({{0, 0}, {5, 7}, {299, 259}}), hab::SampleStream::shared},
        {0, 300, hab::PixelSet::lattice_level(0), hab::SampleStream::per_pixel},  // 76x66 points, many samples
    };
    std::FILE* terminal = std::tmpfile();
    REQUIRE(terminal != nullptr);
    for (std::FILE* where : {static_cast<std::FILE*>(nullptr), terminal}) {
        PixelCountingRenderer counting(direct);
        hab::ProgressRenderer progress(counting, 1000, "test", where);
        CHECK(&progress.scene() == &direct.scene());
        uint64_t expected_samples = 0;
        for (const hab::ShadeRequest& request : requests) {
            hab::ShadeResult want, got;
            direct.shade(lattice, request, want);
            progress.shade(lattice, request, got);
            CHECK(got.pixels == want.pixels);
            CHECK(got.first_sample == want.first_sample);
            CHECK(got.sample_count == want.sample_count);
            CHECK(got.radiance == want.radiance);
            CHECK(got.depth == want.depth);
            expected_samples += static_cast<uint64_t>(want.pixels.size()) * want.sample_count;
            // Chunks split the samples, never the pixels: a sample stays one pass over them all.
            REQUIRE_FALSE(counting.forwarded.empty());
            for (const size_t pixels : counting.forwarded) CHECK(pixels == want.pixels.size());
            // Drawing: chunks of about 65536 samples (cli/progress.cpp), at least one sample each.
            const size_t per_chunk = std::max<size_t>(1, 65536 / want.pixels.size());
            const size_t chunks = where == nullptr ? 1 : (request.sample_count() + per_chunk - 1) / per_chunk;
            CHECK(counting.forwarded.size() == chunks);
            counting.forwarded.clear();
        }
        CHECK(progress.shaded_samples() == expected_samples);
        CHECK(progress.requests() == requests.size());
        CHECK(contains(progress.line(), "100.0%"));  // more than the estimate: capped
        progress.finish();
        hab::ShadeResult unused;
        CHECK_THROWS_AS(progress.shade(lattice, {3, 3, hab::PixelSet::lattice_level(0), hab::SampleStream::shared}, unused),
                        std::invalid_argument);
    }
    std::fflush(terminal);
    std::rewind(terminal);
    std::string drawn;
    for (int c; (c = std::fgetc(terminal)) != EOF;) drawn += static_cast<char>(c);
    std::fclose(terminal);
    CHECK(contains(drawn, "\rtest: "));
    CHECK(drawn.back() == '\n');
}

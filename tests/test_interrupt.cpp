// Interrupted runs leave nothing partial (Ctrl-C, SIGTERM, SIGHUP).
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "cli/interrupt.hpp"

namespace fs = std::filesystem;

extern char** environ;

namespace {

fs::path scratch_dir(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("hab-test-interrupt-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

}  // namespace

TEST_CASE("a signal while a file is being written removes the temporary file and ends the process", "[interrupt]") {
    for (int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
        const fs::path dir = scratch_dir("unit");
        const fs::path temporary = dir / "image.exr.tmp-1";
        const pid_t child = ::fork();
        REQUIRE(child >= 0);
        if (child == 0) {
            hab::install_interrupt_handlers();
            std::ofstream(temporary) << "half a file";
            const hab::PendingTemporaryFile pending(temporary.string());
            ::raise(signal_number);
            ::_exit(0);  // not reached: the handler re-raises with the default action
        }
        int status = 0;
        REQUIRE(::waitpid(child, &status, 0) == child);
        INFO("signal " << signal_number);
        CHECK(WIFSIGNALED(status));
        CHECK(WTERMSIG(status) == signal_number);
        CHECK_FALSE(fs::exists(temporary));
        fs::remove_all(dir);
    }
}

TEST_CASE("a file no longer pending is left alone by a later signal", "[interrupt]") {
    const fs::path dir = scratch_dir("done");
    const fs::path finished = dir / "image.exr";
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        hab::install_interrupt_handlers();
        std::ofstream(finished) << "a whole file";
        { const hab::PendingTemporaryFile pending(finished.string()); }
        ::raise(SIGINT);
        ::_exit(0);
    }
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(WIFSIGNALED(status));
    CHECK(fs::exists(finished));
    fs::remove_all(dir);
}

TEST_CASE("Ctrl-C during a long hab master leaves no file behind", "[interrupt][cli]") {
    const fs::path dir = scratch_dir("cli");
    const std::string out = (dir / "master.exr").string();
    std::vector<std::string> args{HAB_EXE, "master", "--spp", "200000", "--out", out};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    REQUIRE(posix_spawn(&pid, HAB_EXE, &actions, nullptr, argv.data(), environ) == 0);
    posix_spawn_file_actions_destroy(&actions);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ::kill(pid, SIGINT);
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    CHECK(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == SIGINT);
    CHECK(fs::is_empty(dir));
    fs::remove_all(dir);
}

#include "cli/subprocess.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

extern char** environ;

namespace hab::cli {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

std::string self_executable() { return fs::canonical("/proc/self/exe").string(); }

std::string project_python() {
    if (const char* given = std::getenv("HAB_PYTHON"); given != nullptr && given[0] != '\0') return given;
    return std::string(HAB_SOURCE_DIR) + "/.venv/bin/python";
}

std::string project_tool(const std::string& name) { return std::string(HAB_SOURCE_DIR) + "/tools/" + name; }

Subprocess run_program(const std::string& exe, const std::vector<std::string>& args, const fs::path& scratch,
                       const fs::path& input) {
    std::vector<std::string> full{exe};
    full.insert(full.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : full) argv.push_back(a.data());
    argv.push_back(nullptr);
    const fs::path out_path = scratch / "stdout", err_path = scratch / "stderr";
    const std::string in_path = input.empty() ? std::string("/dev/null") : input.string();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, in_path.c_str(), O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) throw std::runtime_error("cannot start " + exe + ": " + std::strerror(spawned));
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) throw std::runtime_error("waiting for " + exe + " failed");
    }
    if (WIFSIGNALED(status)) {
        ::raise(WTERMSIG(status));
        throw std::runtime_error(fmt::format("{} was killed by signal {}", exe, WTERMSIG(status)));
    }
    Subprocess out{WEXITSTATUS(status), read_file(out_path), read_file(err_path)};
    std::error_code ignored;
    fs::remove(out_path, ignored);
    fs::remove(err_path, ignored);
    return out;
}

namespace {

std::string read_all(int fd) {
    std::string out;
    char buffer[65536];
    for (;;) {
        const ssize_t n = ::read(fd, buffer, sizeof buffer);
        if (n > 0) {
            out.append(buffer, static_cast<size_t>(n));
        } else if (n == 0 || errno != EINTR) {
            break;
        }
    }
    return out;
}

}  // namespace

Subprocess run_program_piped(const std::string& exe, const std::vector<std::string>& args, const std::string& input) {
    std::vector<std::string> full{exe};
    full.insert(full.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : full) argv.push_back(a.data());
    argv.push_back(nullptr);
    int in[2], out[2], err[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
        throw std::runtime_error("cannot make pipes for " + exe + ": " + std::strerror(errno));
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, in[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, err[1], STDERR_FILENO);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(in[0]);
    ::close(out[1]);
    ::close(err[1]);
    if (spawned != 0) {
        ::close(in[1]);
        ::close(out[0]);
        ::close(err[0]);
        throw std::runtime_error("cannot start " + exe + ": " + std::strerror(spawned));
    }
    // A child that exits early closes its end: writing then fails (EPIPE, SIGPIPE ignored here).
    struct sigaction ignore {}, previous {};
    ignore.sa_handler = SIG_IGN;
    ::sigaction(SIGPIPE, &ignore, &previous);
    size_t written = 0;
    while (written < input.size()) {
        const ssize_t n = ::write(in[1], input.data() + written, input.size() - written);
        if (n > 0) {
            written += static_cast<size_t>(n);
        } else if (n < 0 && errno == EINTR) {
            continue;
        } else {
            break;
        }
    }
    ::close(in[1]);
    ::sigaction(SIGPIPE, &previous, nullptr);
    Subprocess result;
    result.out = read_all(out[0]);
    result.err = read_all(err[0]);
    ::close(out[0]);
    ::close(err[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) throw std::runtime_error("waiting for " + exe + " failed");
    }
    if (WIFSIGNALED(status)) {
        ::raise(WTERMSIG(status));
        throw std::runtime_error(fmt::format("{} was killed by signal {}", exe, WTERMSIG(status)));
    }
    result.exit_code = WEXITSTATUS(status);
    return result;
}

}  // namespace hab::cli

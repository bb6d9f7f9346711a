#pragma once
// Running the built `hab` executable from a test as a user runs it: in a temporary working
// directory, stdin from /dev/null, stdout and stderr captured.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern char** environ;

namespace hab::test {

struct HabRun {
    int exit_code = -1;  // 128 + signal when killed by a signal
    std::string out;
    std::string err;
};

inline std::string read_text(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Runs `hab args…` in `working_directory`, capturing its output in `capture_directory`
// (files stdout and stderr). Each "NAME=value" of `environment` replaces NAME in the
// inherited environment.
inline HabRun run_hab(const std::filesystem::path& working_directory, const std::filesystem::path& capture_directory,
                      const std::vector<std::string>& args, const std::vector<std::string>& environment = {}) {
    std::vector<std::string> argv_strings = {HAB_EXE};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& s : argv_strings) argv.push_back(s.data());
    argv.push_back(nullptr);

    std::vector<std::string> env_strings = environment;
    for (char** e = environ; *e != nullptr; ++e) {
        const std::string entry(*e);
        bool replaced = false;
        for (const std::string& set : environment) {
            const std::string name = set.substr(0, set.find('=') + 1);
            if (entry.rfind(name, 0) == 0) replaced = true;
        }
        if (!replaced) env_strings.push_back(entry);
    }
    std::vector<char*> envp;
    for (std::string& s : env_strings) envp.push_back(s.data());
    envp.push_back(nullptr);

    const std::filesystem::path out_file = capture_directory / "stdout";
    const std::filesystem::path err_file = capture_directory / "stderr";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addchdir_np(&actions, working_directory.c_str());
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, HAB_EXE, &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    REQUIRE(spawned == 0);
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    HabRun run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    run.out = read_text(out_file);
    run.err = read_text(err_file);
    return run;
}

// A fresh directory under the system's temporary directory, removed with its contents.
class TemporaryDirectory {
public:
    explicit TemporaryDirectory(const std::string& prefix) {
        std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
        REQUIRE(::mkdtemp(pattern.data()) != nullptr);
        root = pattern;
    }
    ~TemporaryDirectory() {
        std::error_code ignored;
        std::filesystem::remove_all(root, ignored);
    }
    TemporaryDirectory(const TemporaryDirectory&) = delete;
    TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;

    std::filesystem::path root;
};

// A temporary working directory for runs of hab with the Vulkan validation layer on.
struct ValidatedSandbox : TemporaryDirectory {
    explicit ValidatedSandbox(const std::string& prefix) : TemporaryDirectory(prefix) {}
    HabRun hab(const std::vector<std::string>& args) const {
        return run_hab(root, root, args, {"HAB_VULKAN_VALIDATION=1"});
    }
    std::string path(const std::string& name) const { return (root / name).string(); }
};

}  // namespace hab::test

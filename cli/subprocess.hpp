#pragma once
// Running another program and collecting what it printed (hab sweep's runs, the FLIP helper).
#include <filesystem>
#include <string>
#include <vector>

namespace hab::cli {

struct Subprocess {
    int exit_code = 0;
    std::string out, err;
};

// Runs `exe` with `args`, standard input from `input` (empty: /dev/null), standard output and
// error through files in `scratch`. A child killed by a signal raises the same signal here
// (Ctrl-C reached it first: stop the same way). Throws std::runtime_error when it cannot start.
Subprocess run_program(const std::string& exe, const std::vector<std::string>& args, const std::filesystem::path& scratch,
                       const std::filesystem::path& input = {});

// Runs `exe` with `args`, writing `input` to its standard input and collecting its standard
// output and error through pipes (no file is made: nothing is left behind when a signal ends
// either process). For programs that read all their input before they write much.
Subprocess run_program_piped(const std::string& exe, const std::vector<std::string>& args, const std::string& input);

// This hab binary.
std::string self_executable();

// The Python of the project's tools (FLIP, Mitsuba masters): $HAB_PYTHON, else the checkout's
// .venv/bin/python (tools/install-deps makes it); and a script of the checkout's tools/.
std::string project_python();
std::string project_tool(const std::string& name);

std::string read_file(const std::filesystem::path& path);

}  // namespace hab::cli

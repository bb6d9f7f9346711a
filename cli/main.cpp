// `hab`: render analytic scenes by hierarchical Monte Carlo image synthesis or a baseline,
// make master images, list the scenes. See cli/commands.hpp for the exit codes.
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.hpp"
#include "cli/interrupt.hpp"

namespace {

void report_error(const std::string& command, const std::string& message) {
    std::fflush(stdout);  // keep what the command printed before its error
    fmt::print(stderr, "{}: error: {}\n", command, message);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace hab::cli;
    hab::install_interrupt_handlers();
    std::string command = "hab";
    try {
        CLI::App app{"hab: hierarchical Monte Carlo image synthesis on a 2D pyramid (Keller) and its baselines"};
        app.require_subcommand(1);
        app.set_version_flag("--version", fmt::format("hab {} (commit {})", kHabVersion, kHabCommit));
        // Subcommands copy these when added: a repeated option takes its last value, as scripts
        // that append overrides expect.
        app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        RenderOptions render_options;
        MasterOptions master_options;
        CLI::App* render = add_render_command(app, render_options);
        CLI::App* master = add_master_command(app, master_options);
        std::vector<std::string> scene_files;
        CLI::App* scenes = add_scenes_command(app, scene_files);
        SweepOptions sweep_options;
        CLI::App* sweep = add_sweep_command(app, sweep_options);
        InspectOptions inspect_options;
        CLI::App* inspect = add_inspect_command(app, inspect_options);
        ViewOptions view_options;
        CLI::App* view = add_view_command(app, view_options);
        SimOptions sim_options;
        CLI::App* sim = add_sim_command(app, sim_options);
        CompareOptions compare_options;
        CLI::App* compare = add_compare_command(app, compare_options);
        ConfigOptions config_options;
        CLI::App* config = add_config_command(app, config_options);

        try {
            app.parse(argc, argv);
        } catch (const CLI::ParseError& error) {
            if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
            for (const CLI::App* selected : app.get_subcommands()) command = "hab " + selected->get_name();
            if (command == "hab" && argc > 1 && argv[1][0] != '-') {
                std::vector<std::string> known;
                for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
                    known.push_back(sub->get_name());
                }
                report_error(command, fmt::format("unknown command '{}' (known: {})", argv[1], fmt::join(known, ", ")));
            } else {
                report_error(command, std::string(error.what()) + " (see `" + command + " --help`)");
            }
            return kExitUsage;
        }

        try {
            if (render->parsed()) {
                command = "hab render";
                return run_render(render_options);
            }
            if (master->parsed()) {
                command = "hab master";
                return run_master(master_options);
            }
            if (view->parsed()) {
                command = "hab view";
                return run_view(view_options);
            }
            if (inspect->parsed()) {
                command = "hab inspect";
                return run_inspect(inspect_options);
            }
            if (sweep->parsed()) {
                command = "hab sweep";
                return run_sweep(sweep_options);
            }
            if (sim->parsed()) {
                command = "hab sim";
                return run_sim(sim_options);
            }
            if (compare->parsed()) {
                command = "hab compare";
                return run_compare(compare_options);
            }
            if (config->parsed()) {
                command = "hab config";
                return run_config(config_options);
            }
            if (scenes->parsed()) {
                command = "hab scenes";
                return run_scenes(scene_files);
            }
        } catch (const UsageError& error) {
            report_error(command, error.what());
            return kExitUsage;
        }
        report_error(command, "no command given");
        return kExitUsage;
    } catch (const std::bad_alloc&) {
        report_error(command, "out of memory: the image (padded to a multiple of 2^levels plus 1 per side for "
                              "hierarchical) is too large");
        return kExitFailure;
    } catch (const std::exception& error) {
        report_error(command, error.what());
        return kExitFailure;
    } catch (...) {
        report_error(command, "unknown exception");
        return kExitFailure;
    }
}

// `hab config`: the controller's configuration as its units declare it (parameters.hpp).
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "hw_model/controller/config.hpp"

namespace hab::cli {

CLI::App* add_config_command(CLI::App& app, ConfigOptions& options) {
    CLI::App* command = app.add_subcommand(
        "config", "Print the controller's resolved configuration (JSON; the defaults unless --hw), its hash, or "
                  "the table of every parameter");
    command->add_option("--hw", options.hw, "A hardware configuration file (docs/controller.md#configuration) to resolve");
    command->add_flag("--hash", options.hash, "Print only the resolved configuration's hash (FNV-1a 64 of its canonical dump)");
    command->add_flag("--markdown", options.markdown,
                      "Print the parameter table (key, default, range, meaning) as docs/controller.md holds it");
    return command;
}

int run_config(const ConfigOptions& options) {
    if (options.hash && options.markdown) throw UsageError("--hash and --markdown exclude each other");
    if (options.markdown) {
        if (!options.hw.empty()) throw UsageError("--markdown prints the declared defaults: it takes no --hw");
        fmt::print("{}", ctl::parameter_table_markdown(ctl::parameter_rows()));
        return kExitSuccess;
    }
    const ctl::ControllerConfig config = options.hw.empty() ? ctl::ControllerConfig{} : hardware_option(options.hw);
    const nlohmann::json resolved = ctl::to_json(config);
    if (options.hash) {
        fmt::print("{}\n", ctl::config_hash(resolved));
    } else {
        fmt::print("{}\n", resolved.dump(2));
    }
    return kExitSuccess;
}

}  // namespace hab::cli

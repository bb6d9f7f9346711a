// libFuzzer target: the controller's hardware configuration (hw_model/controller/config.*),
// fed the bytes as the text of a JSON file, the way load_config reads one.
//
// Documented outcomes: a configuration, nlohmann::json::exception while parsing (not JSON:
// load_config turns it into std::runtime_error) or std::invalid_argument (a bad key or value). Anything else
// escaping, or any sanitizer report, is a finding: abort() so libFuzzer records the input.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "hw_model/controller/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    // Read as load_config reads its file: operator>> from a stream.
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    nlohmann::json json;
    try {
        in >> json;
    } catch (const nlohmann::json::exception&) {
        // Not JSON (a parse_error, or an out_of_range for a number too large: the first
        // finding, regressions/config/number_overflow): load_config reports
        // "<path>: not valid JSON: …".
        return 0;
    }
    try {
        const hab::ctl::ControllerConfig config = hab::ctl::config_from_json(json, "fuzz.json");
        // What hab sim does next with a configuration: resolve it and hash it.
        const nlohmann::json resolved = hab::ctl::to_json(config);
        (void)hab::ctl::config_hash(resolved);
        // A resolved configuration must read back to itself.
        const nlohmann::json again = hab::ctl::to_json(hab::ctl::config_from_json(resolved, "resolved"));
        if (again != resolved) {
            std::fprintf(stderr, "fuzz_config: the resolved configuration does not read back to itself\n%s\n%s\n",
                         resolved.dump().c_str(), again.dump().c_str());
            std::abort();
        }
    } catch (const std::invalid_argument& error) {
        if (std::string(error.what()).rfind("fuzz.json: ", 0) != 0) {
            std::fprintf(stderr, "fuzz_config: message does not name the file: %s\n", error.what());
            std::abort();
        }
    } catch (const std::exception& error) {
        std::fprintf(stderr, "fuzz_config: undocumented exception: %s\n", error.what());
        std::abort();
    }
    return 0;
}

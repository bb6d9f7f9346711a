#include "hw_model/controller/config.hpp"

#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

namespace hab::ctl {
namespace {

// word_format: {"type": fp32 | fp16 | bfloat16 | fixed, "integer_bits", "fraction_bits"}, the
// last two for "fixed" only.
void read_word_format(ConfigReader& top, ControllerConfig& c) {
    const nlohmann::json* j = top.object("word_format");
    if (j == nullptr) return;
    ConfigReader r(*j, top.source(), "word_format");
    std::string type = "fp32";
    uint32_t integer_bits = 8, fraction_bits = 16;
    r.read("type", type);
    r.read("integer_bits", integer_bits, 0, 24);
    r.read("fraction_bits", fraction_bits, 0, 24);
    r.finish();
    if (type == "fp32") {
        c.word_format = WordFormat::fp32();
    } else if (type == "fp16") {
        c.word_format = WordFormat::fp16();
    } else if (type == "bfloat16") {
        c.word_format = WordFormat::bf16();
    } else if (type == "fixed") {
        if (integer_bits + fraction_bits < 1 || integer_bits + fraction_bits > 24) {
            r.fail("word_format.integer_bits", fmt::format("integer_bits + fraction_bits must be in [1, 24], got {} + {}",
                                                           integer_bits, fraction_bits));
        }
        c.word_format = WordFormat::fixed(static_cast<int>(integer_bits), static_cast<int>(fraction_bits));
    } else {
        r.fail("word_format.type", "unknown format '" + type + "' (known: fp32, fp16, bfloat16, fixed)");
    }
    if (type != "fixed" && (j->contains("integer_bits") || j->contains("fraction_bits"))) {
        r.fail("word_format.integer_bits", "integer_bits and fraction_bits only apply to type \"fixed\"");
    }
}

nlohmann::json word_format_json(const WordFormat& format) {
    if (format.kind == WordKind::fixed) {
        return {{"type", "fixed"}, {"integer_bits", format.integer_bits}, {"fraction_bits", format.fraction_bits}};
    }
    return {{"type", format.kind == WordKind::bf16 ? "bfloat16" : format.name()}};
}

void document_word_format(const std::string& prefix, const ControllerConfig& defaults, std::vector<ParameterRow>& rows) {
    rows.push_back({prefix + "word_format.type", word_format_json(defaults.word_format)["type"].get<std::string>(),
                    "fp32, fp16, bfloat16, fixed", "the pyramid's words (see [Word formats](#word-formats))"});
    rows.push_back({prefix + "word_format.integer_bits", "8", "[0, 24]", "fixed point only: integer bits"});
    rows.push_back({prefix + "word_format.fraction_bits", "16", "[0, 24]",
                    "fixed point only: fraction bits (integer_bits + fraction_bits in [1, 24])"});
}

}  // namespace

void declare_parameters(Parameters<LinksConfig>& p) {
    p.group("pass_requests", &LinksConfig::pass_requests);
    p.group("fragments", &LinksConfig::fragments);
    p.group("primary_fragments", &LinksConfig::primary_fragments);
    p.group("memory_requests", &LinksConfig::memory_requests);
    p.group("memory_responses", &LinksConfig::memory_responses);
    p.group("control", &LinksConfig::control);
}

void declare_parameters(Parameters<ControllerConfig>& p) {
    p.number("clock_mhz", &ControllerConfig::clock_mhz, 1e-3, 1e6,
             "core clock (for ms figures and the scan-out's pixel rate)");
    p.whole("watchdog_cycles", &ControllerConfig::watchdog_cycles, 1, UINT64_MAX / 2,
            "cycles without movement before the watchdog throws");
    p.custom({"word_format", read_word_format,
              [](const ControllerConfig& c, nlohmann::json& out) { out["word_format"] = word_format_json(c.word_format); },
              document_word_format});
    p.group("memory", &ControllerConfig::memory);
    p.group("renderer_port", &ControllerConfig::renderer_port);
    p.group("accumulator", &ControllerConfig::accumulator);
    p.group("geometry", &ControllerConfig::geometry);
    p.group("refiner", &ControllerConfig::refiner);
    p.group("failsafe", &ControllerConfig::failsafe);
    p.group("scan_out", &ControllerConfig::scan_out);
    p.group("links", &ControllerConfig::links);
}

ControllerConfig config_from_json(const nlohmann::json& json, const std::string& source) {
    ControllerConfig c;
    ConfigReader top(json, source, "");
    declared_parameters<ControllerConfig>().read(top, c);
    return c;
}

ControllerConfig load_config(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open the configuration file");
    nlohmann::json json;
    try {
        in >> json;
    } catch (const nlohmann::json::exception& error) {
        throw std::runtime_error(path + ": not valid JSON: " + error.what());
    }
    return config_from_json(json, path);
}

nlohmann::json to_json(const ControllerConfig& c) { return declared_parameters<ControllerConfig>().to_json(c); }

std::vector<ParameterRow> parameter_rows() {
    std::vector<ParameterRow> rows;
    declared_parameters<ControllerConfig>().document("", ControllerConfig{}, rows);
    return rows;
}

std::string config_hash(const nlohmann::json& json) {
    const std::string text = json.dump();
    uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char ch : text) {
        h ^= ch;
        h *= 0x100000001b3ull;
    }
    return fmt::format("{:016x}", h);
}

}  // namespace hab::ctl

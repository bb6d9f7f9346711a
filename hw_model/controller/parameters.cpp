#include "hw_model/controller/parameters.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace hab::ctl {

ConfigReader::ConfigReader(const nlohmann::json& json, std::string source, std::string path)
    : json_(json), source_(std::move(source)), path_(std::move(path)) {
    if (!json_.is_object()) fail(path_.empty() ? "the configuration" : path_, "must be a JSON object");
}

void ConfigReader::fail(const std::string& key_path, const std::string& problem) const {
    throw std::invalid_argument(source_ + ": " + key_path + ": " + problem);
}

const nlohmann::json* ConfigReader::find(const std::string& key) {
    known_.insert(key);
    const auto it = json_.find(key);
    return it == json_.end() ? nullptr : &*it;
}

void ConfigReader::read(const std::string& key, uint32_t& value, uint64_t min, uint64_t max) {
    uint64_t v = value;
    read(key, v, min, max);
    value = static_cast<uint32_t>(v);
}

void ConfigReader::read(const std::string& key, uint64_t& value, uint64_t min, uint64_t max) {
    const nlohmann::json* j = find(key);
    if (j == nullptr) return;
    if (!j->is_number_integer() && !j->is_number_unsigned()) fail(key_path(key), "must be a whole number");
    if (j->is_number_integer() && j->get<int64_t>() < 0) {
        fail(key_path(key), fmt::format("must be in [{}, {}], got {}", min, max, j->get<int64_t>()));
    }
    const uint64_t v = j->get<uint64_t>();
    if (v < min || v > max) fail(key_path(key), fmt::format("must be in [{}, {}], got {}", min, max, v));
    value = v;
}

void ConfigReader::read(const std::string& key, double& value, double min, double max) {
    const nlohmann::json* j = find(key);
    if (j == nullptr) return;
    if (!j->is_number()) fail(key_path(key), "must be a number");
    const double v = j->get<double>();
    if (!std::isfinite(v) || v < min || v > max) fail(key_path(key), fmt::format("must be in [{}, {}], got {}", min, max, v));
    value = v;
}

void ConfigReader::read(const std::string& key, bool& value) {
    const nlohmann::json* j = find(key);
    if (j == nullptr) return;
    if (!j->is_boolean()) fail(key_path(key), "must be true or false");
    value = j->get<bool>();
}

void ConfigReader::read(const std::string& key, std::string& value) {
    const nlohmann::json* j = find(key);
    if (j == nullptr) return;
    if (!j->is_string()) fail(key_path(key), "must be a string");
    value = j->get<std::string>();
}

bool ConfigReader::read_numbers(const std::string& key, std::vector<double>& values, double min, double max) {
    const nlohmann::json* j = find(key);
    if (j == nullptr) return false;
    if (!j->is_array() || j->empty()) fail(key_path(key), "must be a non-empty array of numbers");
    values.clear();
    for (const nlohmann::json& e : *j) {
        if (!e.is_number()) fail(key_path(key), "must be a non-empty array of numbers");
        const double v = e.get<double>();
        if (!std::isfinite(v) || v < min || v > max) {
            fail(key_path(key), fmt::format("every entry must be in [{}, {}], got {}", min, max, v));
        }
        values.push_back(v);
    }
    return true;
}

const nlohmann::json* ConfigReader::object(const std::string& key) {
    const nlohmann::json* j = find(key);
    if (j != nullptr && !j->is_object()) fail(key_path(key), "must be a JSON object");
    return j;
}

void ConfigReader::finish() const {
    for (auto it = json_.begin(); it != json_.end(); ++it) {
        if (known_.count(it.key()) == 0) {
            std::string known;
            for (const std::string& k : known_) known += (known.empty() ? "" : ", ") + k;
            fail(key_path(it.key()), "unknown key (known here: " + known + ")");
        }
    }
}

std::string whole_range_text(uint64_t min, uint64_t max) {
    if (max >= kMaxCount) return fmt::format(">= {}", min);
    return fmt::format("[{}, {}]", min, max);
}

std::string number_text(double value) { return fmt::format("{}", value); }

std::string number_range_text(double min, double max) {
    return fmt::format("[{}, {}]", number_text(min), number_text(max));
}

std::string parameter_table_markdown(const std::vector<ParameterRow>& rows) {
    std::string out = "| key | default | range | meaning |\n|---|---|---|---|\n";
    for (const ParameterRow& row : rows) {
        const std::string default_text = row.default_text.empty() ? "" : "`" + row.default_text + "`";
        out += fmt::format("| `{}` | {} | {} | {} |\n", row.key, default_text, row.range, row.meaning);
    }
    return out;
}

}  // namespace hab::ctl

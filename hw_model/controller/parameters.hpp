#pragma once
// The parameters a unit declares for its configuration struct: per key its name, its default
// (the struct's member initializer), its range and what it means. Everything else comes from
// these declarations: the configuration file's parser (unknown keys, types and ranges refused
// naming the file and the key), the resolved configuration (to_json, whose hash the stats
// carry), hw_model/controller/default_config.json and docs/controller.md's parameter table
// (`hab config --markdown`; tests/test_controller_units.cpp fails when they disagree).
//
// A unit's struct `FooConfig` comes with `void declare_parameters(Parameters<FooConfig>&)` in
// the unit's own file; a struct holding it declares it as a group.
#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace hab::ctl {

// Reads one JSON object of a configuration: each key it is asked for, then finish() refuses
// the keys nobody asked for. Errors throw std::invalid_argument "<source>: <key.path>: <problem>".
class ConfigReader {
public:
    ConfigReader(const nlohmann::json& json, std::string source, std::string path);

    [[noreturn]] void fail(const std::string& key_path, const std::string& problem) const;
    std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
    const std::string& source() const { return source_; }
    const std::string& path() const { return path_; }

    // The key's value (nullptr when absent); marks the key known.
    const nlohmann::json* find(const std::string& key);
    void read(const std::string& key, uint32_t& value, uint64_t min, uint64_t max);
    void read(const std::string& key, uint64_t& value, uint64_t min, uint64_t max);
    void read(const std::string& key, double& value, double min, double max);
    void read(const std::string& key, bool& value);
    void read(const std::string& key, std::string& value);
    // A non-empty array of numbers in [min, max]; false when absent.
    bool read_numbers(const std::string& key, std::vector<double>& values, double min, double max);
    // A nested object, or nullptr when absent.
    const nlohmann::json* object(const std::string& key);
    // Refuses every key of the object that was not asked for, listing the known ones.
    void finish() const;

private:
    const nlohmann::json& json_;
    std::string source_;
    std::string path_;
    std::set<std::string> known_;
};

// The upper bound of counts, latencies and sizes that have no design limit (against overflow).
inline constexpr uint64_t kMaxCount = uint64_t{1} << 20;

// One row of the parameter table (docs/controller.md#configuration).
struct ParameterRow {
    std::string key;          // the full path: memory.sram.bytes
    std::string default_text;
    std::string range;        // "[1, 1024]", ">= 0", "flat, dram", or empty
    std::string meaning;
};

// The range of a whole number as the table prints it: ">= min" when max is at least kMaxCount
// (a bound against overflow, not a design limit), else "[min, max]".
std::string whole_range_text(uint64_t min, uint64_t max);
std::string number_range_text(double min, double max);
std::string number_text(double value);  // shortest round-trip text: 148.5, 1000, 0.625

template <class C>
class Parameters;

// The declarations of a struct S, from its declare_parameters (found by argument-dependent
// lookup in namespace hab::ctl).
template <class S>
Parameters<S> declared_parameters() {
    Parameters<S> p;
    declare_parameters(p);
    return p;
}

template <class C>
class Parameters {
public:
    using Read = std::function<void(ConfigReader&, C&)>;
    using Write = std::function<void(const C&, nlohmann::json&)>;  // adds the key to the object
    // Adds the entry's rows, their defaults taken from `defaults` (a group's defaults are its
    // holder's member initializers: each link its own).
    using Document = std::function<void(const std::string& prefix, const C& defaults, std::vector<ParameterRow>&)>;
    struct Entry {
        std::string name;
        Read read;
        Write write;
        Document document;
    };

    // A whole number in [min, max].
    template <class T>
        requires std::is_same_v<T, uint32_t> || std::is_same_v<T, uint64_t>
    Parameters& whole(const char* name, T C::*field, uint64_t min, uint64_t max, std::string meaning) {
        return scalar(name, field, whole_range_text(min, max), std::move(meaning),
                      [name, field, min, max](ConfigReader& r, C& c) { r.read(name, c.*field, min, max); },
                      [field](const C& c) { return std::to_string(c.*field); });
    }
    // A finite number in [min, max].
    Parameters& number(const char* name, double C::*field, double min, double max, std::string meaning) {
        return scalar(name, field, number_range_text(min, max), std::move(meaning),
                      [name, field, min, max](ConfigReader& r, C& c) { r.read(name, c.*field, min, max); },
                      [field](const C& c) { return number_text(c.*field); });
    }
    Parameters& flag(const char* name, bool C::*field, std::string meaning) {
        return scalar(name, field, "", std::move(meaning), [name, field](ConfigReader& r, C& c) { r.read(name, c.*field); },
                      [field](const C& c) { return std::string(c.*field ? "true" : "false"); });
    }
    // One of `known`; anything else is refused as "unknown <noun> '<value>' (known: …)", the
    // noun being the name's last word (record_order: "order").
    Parameters& choice(const char* name, std::string C::*field, std::vector<std::string> known, std::string meaning) {
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        return scalar(
            name, field, list, std::move(meaning),
            [name, field, known, list](ConfigReader& r, C& c) {
                r.read(name, c.*field);
                for (const std::string& k : known) {
                    if (c.*field == k) return;
                }
                r.fail(r.key_path(name), "unknown " + std::string(name).substr(std::string(name).rfind('_') + 1) + " '" +
                                             c.*field + "' (known: " + list + ")");
            },
            [field](const C& c) { return c.*field; });
    }
    // A string whose form a check() of the struct validates (an address mapping).
    Parameters& text(const char* name, std::string C::*field, std::string range, std::string meaning) {
        return scalar(name, field, std::move(range), std::move(meaning),
                      [name, field](ConfigReader& r, C& c) { r.read(name, c.*field); },
                      [field](const C& c) { return c.*field; });
    }
    // A nested object: S's own declarations under "name.".
    template <class S>
    Parameters& group(const char* name, S C::*field) {
        entries_.push_back(Entry{
            name,
            [name, field](ConfigReader& r, C& c) {
                const nlohmann::json* j = r.object(name);
                if (j == nullptr) return;
                ConfigReader sub(*j, r.source(), r.key_path(name));
                declared_parameters<S>().read(sub, c.*field);
            },
            [name, field](const C& c, nlohmann::json& out) { out[name] = declared_parameters<S>().to_json(c.*field); },
            [name, field](const std::string& prefix, const C& defaults, std::vector<ParameterRow>& rows) {
                declared_parameters<S>().document(prefix + name + ".", defaults.*field, rows);
            }});
        return *this;
    }
    // A key read, written and documented by hand (a word format, per-rail arrays).
    Parameters& custom(Entry entry) {
        entries_.push_back(std::move(entry));
        return *this;
    }

    // Modifiers of the entry declared last.
    // Written to the resolved configuration only where `when` holds: a key added after
    // configurations were hashed leaves their resolved form, and so their hashes, unchanged.
    Parameters& written_when(std::function<bool(const C&)> when) {
        Entry& e = entries_.back();
        e.write = [when, write = e.write](const C& c, nlohmann::json& out) {
            if (when(c)) write(c, out);
        };
        return *this;
    }
    template <class T>
    Parameters& written_unless_default(T C::*field) {
        return written_when([field](const C& c) { return !(c.*field == C{}.*field); });
    }
    // Refused, with `problem`, when given while `when` does not hold (keys read before it decide).
    Parameters& accepted_when(std::function<bool(const C&)> when, std::string problem) {
        Entry& e = entries_.back();
        e.read = [name = e.name, when, problem, read = e.read](ConfigReader& r, C& c) {
            if (r.find(name) != nullptr && !when(c)) r.fail(r.key_path(name), problem);
            read(r, c);
        };
        return *this;
    }
    // The resolved configuration holds `value(c)` (a figure derived from the others) for the key.
    Parameters& written_as(std::function<nlohmann::json(const C&)> value) {
        Entry& e = entries_.back();
        e.write = [name = e.name, value](const C& c, nlohmann::json& out) { out[name] = value(c); };
        return *this;
    }
    // The table's default column for the entry declared last (a scalar entry).
    Parameters& default_text(std::string text) {
        Entry& e = entries_.back();
        e.document = [document = e.document, text](const std::string& prefix, const C& defaults,
                                                   std::vector<ParameterRow>& rows) {
            const size_t first = rows.size();
            document(prefix, defaults, rows);
            for (size_t i = first; i < rows.size(); ++i) rows[i].default_text = text;
        };
        return *this;
    }
    // A check of the whole struct once its keys are read (before unknown keys are refused);
    // it calls r.fail for what it refuses.
    Parameters& check(std::function<void(ConfigReader&, const C&)> check) {
        checks_.push_back(std::move(check));
        return *this;
    }

    // Reads the object `r` stands for into `c` (absent keys keep c's values), in declaration
    // order, then the checks, then refuses unknown keys.
    void read(ConfigReader& r, C& c) const {
        for (const Entry& e : entries_) e.read(r, c);
        for (const auto& check : checks_) check(r, c);
        r.finish();
    }
    nlohmann::json to_json(const C& c) const {
        nlohmann::json out = nlohmann::json::object();
        for (const Entry& e : entries_) e.write(c, out);
        return out;
    }
    void document(const std::string& prefix, const C& defaults, std::vector<ParameterRow>& rows) const {
        for (const Entry& e : entries_) e.document(prefix, defaults, rows);
    }

private:
    template <class T, class ReadFn, class TextFn>
    Parameters& scalar(const char* name, T C::*field, std::string range, std::string meaning, ReadFn read, TextFn text) {
        entries_.push_back(Entry{
            name, read, [name, field](const C& c, nlohmann::json& out) { out[name] = c.*field; },
            [name, range = std::move(range), meaning = std::move(meaning), text](
                const std::string& prefix, const C& defaults, std::vector<ParameterRow>& rows) {
                rows.push_back(ParameterRow{prefix + name, text(defaults), range, meaning});
            }});
        return *this;
    }

    std::vector<Entry> entries_;
    std::vector<std::function<void(ConfigReader&, const C&)>> checks_;
};

// The table as docs/controller.md prints it (a Markdown table, one row per key).
std::string parameter_table_markdown(const std::vector<ParameterRow>& rows);

}  // namespace hab::ctl

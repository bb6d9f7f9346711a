#include "hw_model/controller/trace.hpp"

#include <bitset>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <unistd.h>

namespace hab::ctl {

TraceWindow parse_trace_window(const std::string& text) {
    const size_t colon = text.find(':');
    auto number = [&](const std::string& part) {
        // At most 19 digits: every such number fits in 64 bits (std::stoull would throw out_of_range).
        if (part.empty() || part.size() > 19 || part.find_first_not_of("0123456789") != std::string::npos) {
            throw std::invalid_argument("trace window '" + text + "': expected A:B, two cycle numbers with A <= B");
        }
        return std::stoull(part);
    };
    if (colon == std::string::npos) throw std::invalid_argument("trace window '" + text + "': expected A:B");
    const TraceWindow w{number(text.substr(0, colon)), number(text.substr(colon + 1))};
    if (w.first > w.last) throw std::invalid_argument("trace window '" + text + "': A must not be after B");
    return w;
}

namespace {

// VCD identifiers: printable characters '!' .. '~', base 94.
std::string vcd_id(size_t n) {
    std::string id;
    do {
        id += static_cast<char>('!' + n % 94);
        n /= 94;
    } while (n > 0);
    return id;
}

std::string json_string(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
    return out + "\"";
}

}  // namespace

Tracer::Tracer(const Simulator& sim, TraceWindow window, std::string vcd_path, std::string chrome_path, double clock_mhz)
    : sim_(sim), window_(window), vcd_path_(std::move(vcd_path)), chrome_path_(std::move(chrome_path)), clock_mhz_(clock_mhz) {
    const std::string suffix = ".tmp-" + std::to_string(::getpid());
    if (!vcd_path_.empty()) {
        vcd_tmp_ = vcd_path_ + suffix;
        vcd_.open(vcd_tmp_, std::ios::trunc);
        if (!vcd_) throw std::runtime_error("cannot write the trace '" + vcd_path_ + "'");
    }
    if (!chrome_path_.empty()) {
        chrome_tmp_ = chrome_path_ + suffix;
        chrome_.open(chrome_tmp_, std::ios::trunc);
        if (!chrome_) throw std::runtime_error("cannot write the trace '" + chrome_path_ + "'");
    }
    const size_t units = sim.units().size(), links = sim.links().size();
    unit_state_.assign(units, -1);
    span_start_.assign(units, 0);
    link_occupancy_.assign(links, -1);
    for (size_t i = 0; i < units; ++i) unit_ids_.push_back(vcd_id(i));
    for (size_t i = 0; i < links; ++i) link_ids_.push_back(vcd_id(units + i));
    if (vcd_.is_open()) write_vcd_header();
    if (chrome_.is_open()) {
        chrome_ << "{\"displayTimeUnit\": \"ns\", \"traceEvents\": [\n";
        for (size_t i = 0; i < units; ++i) {
            chrome_ << (first_event_ ? "" : ",\n") << "{\"ph\": \"M\", \"name\": \"thread_name\", \"pid\": 1, \"tid\": " << i
                    << ", \"args\": {\"name\": " << json_string(sim.units()[i]->name()) << "}}";
            first_event_ = false;
        }
    }
}

Tracer::~Tracer() {
    // A tracer destroyed without finish() (an error): remove the temporary files.
    if (!finished_) {
        vcd_.close();
        chrome_.close();
        std::error_code ignored;
        if (!vcd_tmp_.empty()) std::filesystem::remove(vcd_tmp_, ignored);
        if (!chrome_tmp_.empty()) std::filesystem::remove(chrome_tmp_, ignored);
    }
}

void Tracer::write_vcd_header() {
    vcd_ << "$comment hab controller model: unit states (0 idle, 1 busy, 2 stalled) and link occupancy, cycles "
         << window_.first << " to " << window_.last << " $end\n";
    vcd_ << "$timescale 1 ns $end\n";
    vcd_ << "$scope module controller $end\n";
    vcd_ << "$scope module units $end\n";
    for (size_t i = 0; i < sim_.units().size(); ++i) {
        vcd_ << "$var wire 2 " << unit_ids_[i] << " " << sim_.units()[i]->name() << " $end\n";
    }
    vcd_ << "$upscope $end\n$scope module links $end\n";
    for (size_t i = 0; i < sim_.links().size(); ++i) {
        std::string name = sim_.links()[i]->name();
        for (char& c : name) {
            if (c == '.') c = '_';
        }
        vcd_ << "$var reg 32 " << link_ids_[i] << " " << name << " $end\n";
    }
    vcd_ << "$upscope $end\n$upscope $end\n$enddefinitions $end\n";
}

void Tracer::end_span(size_t unit, uint64_t end_cycle) {
    if (unit_state_[unit] < 0 || !chrome_.is_open()) return;
    static const char* kNames[] = {"idle", "busy", "stalled"};
    if (unit_state_[unit] != 0) {  // idle spans are left out: the gaps
        chrome_ << (first_event_ ? "" : ",\n") << "{\"ph\": \"X\", \"name\": \"" << kNames[unit_state_[unit]]
                << "\", \"pid\": 1, \"tid\": " << unit << ", \"ts\": " << micros(span_start_[unit])
                << ", \"dur\": " << micros(end_cycle) - micros(span_start_[unit]) << "}";
        first_event_ = false;
    }
}

void Tracer::sample(uint64_t cycle) {
    if (cycle < window_.first || cycle > window_.last || finished_) return;
    bool time_written = false;
    auto stamp = [&] {
        if (!time_written && vcd_.is_open()) vcd_ << "#" << cycle << "\n";
        time_written = true;
    };
    for (size_t i = 0; i < sim_.units().size(); ++i) {
        const int state = static_cast<int>(sim_.units()[i]->state());
        if (state == unit_state_[i]) continue;
        stamp();
        if (vcd_.is_open()) vcd_ << "b" << std::bitset<2>(static_cast<unsigned>(state)) << " " << unit_ids_[i] << "\n";
        end_span(i, cycle);
        unit_state_[i] = state;
        span_start_[i] = cycle;
    }
    for (size_t i = 0; i < sim_.links().size(); ++i) {
        const auto occupancy = static_cast<int64_t>(sim_.links()[i]->occupancy());
        if (occupancy == link_occupancy_[i]) continue;
        stamp();
        if (vcd_.is_open()) vcd_ << "b" << std::bitset<32>(static_cast<unsigned long long>(occupancy)).to_string() << " " << link_ids_[i] << "\n";
        if (chrome_.is_open()) {
            chrome_ << (first_event_ ? "" : ",\n") << "{\"ph\": \"C\", \"name\": " << json_string(sim_.links()[i]->name())
                    << ", \"pid\": 1, \"ts\": " << micros(cycle) << ", \"args\": {\"occupancy\": " << occupancy << "}}";
            first_event_ = false;
        }
        link_occupancy_[i] = occupancy;
    }
    started_ = true;
}

void Tracer::finish() {
    if (finished_) return;
    const uint64_t end = std::min(window_.last + 1, sim_.cycle());
    for (size_t i = 0; i < unit_state_.size(); ++i) end_span(i, std::max(end, span_start_[i]));
    if (vcd_.is_open()) {
        vcd_ << "#" << std::max<uint64_t>(end, window_.first) << "\n";
        vcd_.close();
        if (!vcd_) throw std::runtime_error("cannot write the trace '" + vcd_path_ + "'");
        std::filesystem::rename(vcd_tmp_, vcd_path_);
    }
    if (chrome_.is_open()) {
        chrome_ << "\n]}\n";
        chrome_.close();
        if (!chrome_) throw std::runtime_error("cannot write the trace '" + chrome_path_ + "'");
        std::filesystem::rename(chrome_tmp_, chrome_path_);
    }
    finished_ = true;
}

}  // namespace hab::ctl

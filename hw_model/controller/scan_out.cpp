#include "hw_model/controller/scan_out.hpp"

#include <algorithm>

namespace hab::ctl {

void declare_parameters(Parameters<ScanOutConfig>& p) {
    p.flag("enabled", &ScanOutConfig::enabled, "false: no scan-out (no display reads, no display image)");
    p.number("pixel_clock_mhz", &ScanOutConfig::pixel_clock_mhz, 1e-3, 1e6, "display pixel clock");
    p.whole("max_outstanding", &ScanOutConfig::max_outstanding, 1, 65536, "reads in flight");
}

ScanOut::ScanOut(std::string name, const ScanOutConfig& config, double clock_mhz, const PyramidStore& store,
                 Link<LevelDone>& level_done, Link<MemRequest>& memory_requests, Link<MemResponse>& memory_responses,
                 StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      pixels_per_cycle_(config.pixel_clock_mhz / clock_mhz),
      budget_cap_(std::max(1.0, pixels_per_cycle_)),
      store_(store),
      level_done_(level_done),
      requests_(memory_requests),
      responses_(memory_responses),
      frame_(store.lattice().width(), store.lattice().height()),
      frames_(stats.counter("frames")),
      pixels_(stats.counter("pixels")),
      underrun_cycles_(stats.counter("underrun_cycles")),
      final_frame_cycle_(stats.counter("final_frame_cycle")) {
    for (int l = 0; l <= store.lattice().levels(); ++l) {
        frames_per_level_.push_back(&stats.counter("frames_at_level." + std::to_string(l)));
    }
    consumes(level_done_);
    produces(requests_);
    consumes(responses_);
}

Rgb ScanOut::display_pixel(int x, int y) const {
    const int s = stride_;
    const int lw = level_width_;
    const int x0 = x >> shift_, y0 = y >> shift_, fx = x & (s - 1), fy = y & (s - 1);  // x / s, x % s (x >= 0)
    auto v = [&](int a, int b) { return values_[static_cast<size_t>(b) * static_cast<size_t>(lw) + static_cast<size_t>(a)]; };
    if (fx == 0 && fy == 0) return v(x0, y0);
    const int x1 = fx == 0 ? x0 : x0 + 1, y1 = fy == 0 ? y0 : y0 + 1;
    const auto sf = static_cast<float>(s);
    const float wx = static_cast<float>(fx) / sf, wy = static_cast<float>(fy) / sf;
    Rgb out;
    for (int c = 0; c < kChannels; ++c) {
        const float top = v(x0, y0)[c] * (1.0f - wx) + v(x1, y0)[c] * wx;
        const float bottom = v(x0, y1)[c] * (1.0f - wx) + v(x1, y1)[c] * wx;
        out[c] = top * (1.0f - wy) + bottom * wy;
    }
    return out;
}

bool ScanOut::next_pixel_ready() const {
    const int s = stride_;
    const auto needed = static_cast<size_t>((emit_y_ + s - 1) >> shift_) * static_cast<size_t>(level_width_) +
                        static_cast<size_t>((emit_x_ + s - 1) >> shift_);
    return received_ > needed;
}

void ScanOut::tick(uint64_t cycle) {
    while (level_done_.can_pop()) finest_complete_ = std::max(finest_complete_, level_done_.pop().level);
    bool worked = false;
    // Responses: a read of a frame already shown (its last pixels did not need it) is dropped.
    while (responses_.can_pop()) {
        const MemResponse response = responses_.pop();
        --outstanding_;
        worked = true;
        if (!frame_active_ || response.tag != frame_tag_) continue;
        values_[received_] = store_.output(points_[received_]);
        ++received_;
    }
    if (!config_.enabled || final_frame_done_) {
        set_state(UnitState::idle);
        return;
    }
    const Lattice& lattice = store_.lattice();
    if (!frame_active_) {
        if (finest_complete_ < 0) {
            set_state(UnitState::idle);
            return;
        }
        frame_active_ = true;
        ++frame_tag_;
        frame_level_ = finest_complete_;
        points_ = lattice.lattice_points(frame_level_);
        stride_ = lattice.stride(frame_level_);
        shift_ = lattice.levels() - frame_level_;
        emit_x_ = emit_y_ = 0;
        level_width_ = lattice.level_width(frame_level_);
        values_.assign(points_.size(), Rgb{});
        issued_ = received_ = emitted_ = 0;
        budget_ = 0.0;
    }
    while (issued_ < points_.size() && outstanding_ < config_.max_outstanding && requests_.can_push()) {
        requests_.push(MemRequest{MemOp::read, store_.output_address(points_[issued_]), store_.value_bytes(), frame_tag_});
        ++issued_;
        ++outstanding_;
        worked = true;
    }
    budget_ = next_budget(budget_);
    const int w = lattice.width(), h = lattice.height();
    const size_t total = static_cast<size_t>(w) * static_cast<size_t>(h);
    bool underrun = false;
    while (budget_ >= 1.0 && emitted_ < total) {
        if (!next_pixel_ready()) {
            underrun = true;
            break;
        }
        frame_.at(emit_x_, emit_y_) = display_pixel(emit_x_, emit_y_);
        ++emitted_;
        if (++emit_x_ == w) {
            emit_x_ = 0;
            ++emit_y_;
        }
        ++pixels_;
        budget_ -= 1.0;
        worked = true;
    }
    if (underrun) ++underrun_cycles_;
    if (emitted_ == total) {
        ++frames_;
        ++*frames_per_level_[static_cast<size_t>(frame_level_)];
        last_frame_ = frame_;
        last_frame_level_ = frame_level_;
        if (on_frame) on_frame(frame_, frame_level_, cycle);
        frame_active_ = false;
        if (frame_level_ == lattice.levels()) {
            final_frame_done_ = true;
            final_frame_cycle_ = cycle + 1;
        }
    }
    if (worked) note_progress();
    set_state(worked ? UnitState::busy : underrun ? UnitState::stalled : UnitState::busy);
}

Unit::Quiet ScanOut::quiet(uint64_t from) {
    quiet_underrun_ = false;
    quiet_cycles_ = 0;
    if (level_done_.can_pop() || responses_.can_pop()) return Quiet{from, state(), false};
    if (!config_.enabled || final_frame_done_) return Quiet{UINT64_MAX, UnitState::idle, false};
    if (!frame_active_) return Quiet{finest_complete_ < 0 ? UINT64_MAX : from, UnitState::idle, false};
    if (issued_ < points_.size() && outstanding_ < config_.max_outstanding && !requests_.full()) {
        return Quiet{from, state(), false};
    }
    // The pixel clock: the first cycle whose budget reaches a pixel (the same double adds).
    double budget = next_budget(budget_);
    if (budget >= 1.0) {
        if (next_pixel_ready()) return Quiet{from, state(), false};
        quiet_underrun_ = true;  // an underrun lasts until a response arrives
        return Quiet{UINT64_MAX, UnitState::stalled, false};
    }
    uint64_t k = 1;
    double after = budget;  // the budget after the k quiet ticks
    for (; (budget = next_budget(budget)) < 1.0; ++k) after = budget;
    quiet_cycles_ = k;
    quiet_budget_ = after;
    return Quiet{from + k, UnitState::busy, false};
}

void ScanOut::skip(uint64_t n) {
    if (!config_.enabled || final_frame_done_ || !frame_active_) return;
    if (n > 0 && n == quiet_cycles_) {  // the whole stretch: the budget quiet() reached by the same adds
        budget_ = quiet_budget_;
        return;
    }
    for (uint64_t i = 0; i < n; ++i) {
        const double b = next_budget(budget_);
        if (b == budget_) break;  // at the cap: it stays there
        budget_ = b;
    }
    if (quiet_underrun_) underrun_cycles_ += n;
}

std::string ScanOut::waiting_on() const {
    if (final_frame_done_) return "nothing (final frame shown)";
    if (!frame_active_) return "a completed level on '" + level_done_.name() + "'";
    return "frame of level " + std::to_string(frame_level_) + ": " + std::to_string(received_) + " of " +
           std::to_string(points_.size()) + " values read, " + std::to_string(emitted_) + " pixels shown";
}

}  // namespace hab::ctl

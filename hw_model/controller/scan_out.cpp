#include "hw_model/controller/scan_out.hpp"

#include <algorithm>

namespace hab::ctl {

ScanOut::ScanOut(std::string name, const ScanOutConfig& config, double clock_mhz, const PyramidStore& store,
                 Link<LevelDone>& level_done, Link<MemRequest>& memory_requests, Link<MemResponse>& memory_responses,
                 StatsRegistry& stats)
    : Unit(std::move(name)),
      config_(config),
      pixels_per_cycle_(config.pixel_clock_mhz / clock_mhz),
      store_(store),
      level_done_(level_done),
      requests_(memory_requests),
      responses_(memory_responses),
      frame_(store.lattice().width(), store.lattice().height()),
      frames_(stats.add_counter("scan_out.frames")),
      pixels_(stats.add_counter("scan_out.pixels")),
      underrun_cycles_(stats.add_counter("scan_out.underrun_cycles")),
      final_frame_cycle_(stats.add_counter("scan_out.final_frame_cycle")) {
    for (int l = 0; l <= store.lattice().levels(); ++l) {
        frames_per_level_.push_back(&stats.add_counter("scan_out.frames_at_level." + std::to_string(l)));
    }
    consumes(level_done_);
    produces(requests_);
    consumes(responses_);
}

Rgb ScanOut::display_pixel(int x, int y) const {
    const int s = stride_;
    const int lw = level_width_;
    const int x0 = x / s, y0 = y / s, fx = x % s, fy = y % s;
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

void ScanOut::tick(uint64_t cycle) {
    while (level_done_.can_pop()) finest_complete_ = std::max(finest_complete_, level_done_.pop().level);
    if (!config_.enabled || final_frame_done_) {
        set_state(UnitState::idle);
        return;
    }
    bool worked = false;
    const Lattice& lattice = store_.lattice();
    while (responses_.can_pop()) {
        responses_.pop();
        values_[received_] = store_.value(points_[received_]);
        ++received_;
        worked = true;
    }
    if (!frame_active_) {
        if (finest_complete_ < 0) {
            set_state(UnitState::idle);
            return;
        }
        frame_active_ = true;
        frame_level_ = finest_complete_;
        points_ = lattice.lattice_points(frame_level_);
        stride_ = lattice.stride(frame_level_);
        level_width_ = lattice.level_width(frame_level_);
        values_.assign(points_.size(), Rgb{});
        issued_ = received_ = emitted_ = 0;
        budget_ = 0.0;
    }
    while (issued_ < points_.size() && issued_ - received_ < config_.max_outstanding && requests_.can_push()) {
        requests_.push(MemRequest{MemOp::read, store_.value_address(points_[issued_]), store_.value_bytes(), 0});
        ++issued_;
        worked = true;
    }
    budget_ = std::min(budget_ + pixels_per_cycle_, std::max(1.0, pixels_per_cycle_));
    const int w = lattice.width(), h = lattice.height();
    const int s = stride_;
    const auto lw = static_cast<size_t>(level_width_);
    const size_t total = static_cast<size_t>(w) * static_cast<size_t>(h);
    bool underrun = false;
    while (budget_ >= 1.0 && emitted_ < total) {
        const int x = static_cast<int>(emitted_ % static_cast<size_t>(w)), y = static_cast<int>(emitted_ / static_cast<size_t>(w));
        const auto needed = static_cast<size_t>((y + s - 1) / s) * lw + static_cast<size_t>((x + s - 1) / s);
        if (received_ <= needed) {
            underrun = true;
            break;
        }
        frame_.at(x, y) = display_pixel(x, y);
        ++emitted_;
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

std::string ScanOut::waiting_on() const {
    if (final_frame_done_) return "nothing (final frame shown)";
    if (!frame_active_) return "a completed level on '" + level_done_.name() + "'";
    return "frame of level " + std::to_string(frame_level_) + ": " + std::to_string(received_) + " of " +
           std::to_string(points_.size()) + " values read, " + std::to_string(emitted_) + " pixels shown";
}

}  // namespace hab::ctl

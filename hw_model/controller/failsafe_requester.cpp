#include "hw_model/controller/failsafe_requester.hpp"

#include <algorithm>

namespace hab::ctl {

void declare_parameters(Parameters<FailsafeConfig>& p) {
    p.whole("cycles_per_tile", &FailsafeConfig::cycles_per_tile, 0, kMaxCount,
            "per tile of the mask hierarchy holding a pending point");
}

FailsafeRequester::FailsafeRequester(std::string name, const FailsafeConfig& config, const Lattice& lattice,
                                     std::vector<uint32_t> drawn_per_level, std::vector<uint32_t> localized_count_per_level,
                                     Link<LocalizedPoint>& localized, Link<FailsafeRequest>& requests, StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      lattice_(lattice),
      drawn_(std::move(drawn_per_level)),
      localized_count_(std::move(localized_count_per_level)),
      localized_(localized),
      requests_(requests),
      masked_passes_(stats.counter("masked_passes")),
      masked_points_(stats.counter("masked_points")),
      tiles_visited_(stats.counter("tiles_visited")),
      tiles_culled_(stats.counter("tiles_culled")),
      walk_cycles_(stats.counter("walk_cycles")) {
    consumes(localized_);
    produces(requests_);
}

FailsafeRequester::Walk FailsafeRequester::walk(const Lattice& lattice, const std::vector<Pixel>& pending) {
    const int w = lattice.padded_width(), h = lattice.padded_height();
    // A summed-area table of the mask answers "does this tile hold a pending point" in O(1).
    std::vector<uint32_t> sat(static_cast<size_t>(w + 1) * static_cast<size_t>(h + 1), 0);
    auto at = [&](int x, int y) -> uint32_t& { return sat[static_cast<size_t>(y) * static_cast<size_t>(w + 1) + static_cast<size_t>(x)]; };
    for (const Pixel& p : pending) at(p.x + 1, p.y + 1) = 1;
    for (int y = 1; y <= h; ++y) {
        for (int x = 1; x <= w; ++x) at(x, y) += at(x - 1, y) + at(x, y - 1) - at(x - 1, y - 1);
    }
    auto count = [&](int x0, int y0, int x1, int y1) {  // [x0, x1) x [y0, y1), clipped
        x1 = std::min(x1, w);
        y1 = std::min(y1, h);
        if (x0 >= x1 || y0 >= y1) return uint32_t{0};
        return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
    };
    Walk out;
    auto visit = [&](auto&& self, int x0, int y0, int size) -> void {
        if (x0 >= w || y0 >= h) return;  // outside the padded image: not a tile
        if (count(x0, y0, x0 + size, y0 + size) == 0) {
            ++out.culled;
            return;
        }
        ++out.visited;
        if (size == 1) {
            out.pixels.push_back(Pixel{x0, y0});
            return;
        }
        const int half = size / 2;
        self(self, x0, y0, half);
        self(self, x0 + half, y0, half);
        self(self, x0, y0 + half, half);
        self(self, x0 + half, y0 + half, half);
    };
    const int tile = 1 << lattice.levels();
    for (int y = 0; y < h; y += tile) {
        for (int x = 0; x < w; x += tile) visit(visit, x, y, tile);
    }
    return out;
}

void FailsafeRequester::tick(uint64_t) {
    if (ready_) {
        if (walk_cycles_left_ > 0) {
            --walk_cycles_left_;
            ++walk_cycles_;
            note_progress();
            set_state(UnitState::busy);
            return;
        }
        if (!requests_.can_push()) {
            set_state(UnitState::stalled);
            return;
        }
        requests_.push(std::move(*ready_));
        ready_.reset();
        set_state(UnitState::busy);
        return;
    }
    bool worked = false;
    while (localized_.can_pop() && !ready_) {
        const LocalizedPoint point = localized_.pop();
        worked = true;
        if (!point.end_of_level) {
            pending_.push_back(point.pixel);
            continue;
        }
        const auto l = static_cast<size_t>(point.level);
        FailsafeRequest request{point.level, false, drawn_[l], localized_count_[l], {}};
        if (localized_count_[l] > drawn_[l] && !pending_.empty()) {
            Walk w = walk(lattice_, pending_);
            request.needed = true;
            request.pixels = std::move(w.pixels);
            tiles_visited_ += w.visited;
            tiles_culled_ += w.culled;
            walk_cycles_left_ = w.visited * config_.cycles_per_tile;
            ++masked_passes_;
            masked_points_ += request.pixels.size();
        }
        pending_.clear();
        ready_ = std::move(request);
    }
    set_state(worked ? UnitState::busy : UnitState::idle);
}

Unit::Quiet FailsafeRequester::quiet(uint64_t from) {
    if (ready_) {
        if (walk_cycles_left_ > 0) return Quiet{from + walk_cycles_left_, UnitState::busy, true};
        return Quiet{requests_.full() ? UINT64_MAX : from, UnitState::stalled, false};
    }
    return Quiet{localized_.can_pop() ? from : UINT64_MAX, UnitState::idle, false};
}

void FailsafeRequester::skip(uint64_t n) {
    if (!ready_ || walk_cycles_left_ == 0) return;  // idle, or stalled on a full request link
    walk_cycles_left_ -= n;  // n <= walk_cycles_left_
    walk_cycles_ += n;
    note_progress(n);
}

std::string FailsafeRequester::waiting_on() const {
    if (ready_ && walk_cycles_left_ > 0) return "walking the tile hierarchy (" + std::to_string(walk_cycles_left_) + " cycles left)";
    if (ready_) return "room in link '" + requests_.name() + "'";
    return "localized points on '" + localized_.name() + "'";
}

}  // namespace hab::ctl

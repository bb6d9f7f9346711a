#include "hw_model/controller/pass_scheduler.hpp"

#include <stdexcept>

namespace hab::ctl {

const char* to_string(SchedulePolicy policy) {
    return policy == SchedulePolicy::sample_major ? "sample-major" : "level-major";
}

SchedulePolicy parse_schedule_policy(const std::string& name) {
    if (name == "sample-major") return SchedulePolicy::sample_major;
    if (name == "level-major") return SchedulePolicy::level_major;
    throw std::invalid_argument("unknown schedule '" + name + "' (known: sample-major, level-major)");
}

PassScheduler::PassScheduler(std::string name, SchedulePolicy policy, const Lattice& lattice,
                             const std::vector<uint32_t>& drawn, uint32_t primary_spp, Link<PassRequest>& passes,
                             Link<RefineCommand>& refine, Link<PassDone>& pass_done, Link<PassDone>* geometry_done,
                             Link<FailsafeRequest>& failsafe, Link<LevelDone>& level_done, StatsScope stats)
    : Unit(std::move(name)),
      lattice_(lattice),
      passes_(passes),
      refine_(refine),
      pass_done_(pass_done),
      geometry_done_(geometry_done),
      failsafe_(failsafe),
      level_done_(level_done),
      estimation_cycles_(stats.frame_counter("phase.estimation.cycles")),
      decide_cycles_(stats.frame_counter("phase.decide.cycles")),
      failsafe_cycles_(stats.frame_counter("phase.failsafe.cycles")),
      finalize_cycles_(stats.frame_counter("phase.finalize.cycles")),
      reconstruction_cycles_(stats.frame_counter("cycles.reconstruction")),
      pass_stall_cycles_(stats.counter("pass_stall_cycles")) {
    const int m = lattice.levels();
    ready_after_.assign(static_cast<size_t>(m) + 1, 0);
    auto add = [&](int level, uint32_t first, uint32_t end, PixelSet pixels) {
        if (first < end) plan_.push_back(PassRequest{0, PassKind::estimation, level, first, end, std::move(pixels)});
    };
    if (primary_spp > 0) {  // first of all: every level waits for it
        if (geometry_done == nullptr) throw std::logic_error("scheduler: a primary pass with no geometry builder");
        plan_.push_back(PassRequest{0, PassKind::primary, m, 0, primary_spp, PixelSet::lattice_level(m)});
    }
    if (policy == SchedulePolicy::sample_major) {
        for (int l = m; l >= 0; --l) {
            add(l, l == m ? 0 : drawn[static_cast<size_t>(l) + 1], drawn[static_cast<size_t>(l)], PixelSet::lattice_level(l));
        }
        for (size_t& r : ready_after_) r = plan_.size();
    } else {
        for (int l = 0; l <= m; ++l) {
            add(l, 0, drawn[static_cast<size_t>(l)], l == 0 ? PixelSet::lattice_level(0) : PixelSet::list(lattice.new_points(l)));
            ready_after_[static_cast<size_t>(l)] = plan_.size();
        }
    }
    estimation_done_.assign(plan_.size(), false);
    for (int l = 0; l <= m; ++l) {
        const std::string p = "level." + std::to_string(l) + ".";
        level_counters_.push_back(LevelCounters{&stats.frame_counter(p + "estimates_ready_cycle"),
                                                &stats.frame_counter(p + "decide_cycles"),
                                                &stats.frame_counter(p + "failsafe_cycles"),
                                                &stats.frame_counter(p + "finalize_cycles"),
                                                &stats.frame_counter(p + "complete_cycle")});
    }
    produces(passes_);
    produces(refine_);
    consumes(pass_done_);
    if (geometry_done_ != nullptr) consumes(*geometry_done_);
    consumes(failsafe_);
    consumes(level_done_);
}

uint32_t PassScheduler::add_emitter_edge_pass(uint32_t samples, std::function<std::vector<Pixel>()> edge_pixels) {
    if (plan_.empty() || plan_.front().kind != PassKind::primary) {
        throw std::logic_error("scheduler: emitter-edge samples need the primary pass");
    }
    if (next_pass_ != 0) throw std::logic_error("scheduler: the edge pass is planned before the first pass is issued");
    const int m = lattice_.levels();
    plan_.insert(plan_.begin() + 1, PassRequest{0, PassKind::primary, m, 0, samples, PixelSet::list({})});
    estimation_done_.insert(estimation_done_.begin() + 1, false);
    for (size_t& r : ready_after_) ++r;  // every level waited for the primary pass: now for this one too
    edge_pass_ = 1;
    edge_pixels_ = std::move(edge_pixels);
    return 1;
}

void PassScheduler::tick(uint64_t cycle) {
    if (finished_) {
        set_state(UnitState::idle);
        return;
    }
    bool worked = false;
    bool stalled = false;
    // Pass boundaries.
    while (pass_done_waiting()) {
        const PassDone d = pass_done_.can_pop() ? pass_done_.pop() : geometry_done_->pop();
        const auto it = in_flight_.find(d.pass_id);
        if (it == in_flight_.end()) throw std::logic_error("scheduler: completion of unknown pass " + std::to_string(d.pass_id));
        const PassRequest pass = std::move(it->second);
        in_flight_.erase(it);
        if (pass.kind != PassKind::failsafe) {  // estimation and primary passes: the plan
            estimation_done_[pass.id] = true;
            while (estimation_done_prefix_ < estimation_done_.size() && estimation_done_[estimation_done_prefix_]) {
                ++estimation_done_prefix_;
            }
        } else {
            if (stage_ != Stage::failsafe_pass || pass.level != level_) throw std::logic_error("scheduler: unexpected failsafe pass");
            stage_ = Stage::finalizing;
            refine_pending_ = RefineCommand{level_, true};
        }
        if (on_pass_done) on_pass_done(pass, cycle);
        worked = true;
    }
    // Issue passes: a failsafe pass first, then the estimation plan.
    if (failsafe_pass_) {
        if (passes_.can_push()) {
            in_flight_.emplace(failsafe_pass_->id, *failsafe_pass_);
            passes_.push(std::move(*failsafe_pass_));
            failsafe_pass_.reset();
            worked = true;
        } else {
            stalled = true;
        }
    }
    while (!failsafe_pass_ && next_pass_ < plan_.size() && passes_.can_push()) {
        if (next_pass_ == edge_pass_) {  // the edge pixels are known once the G-buffer is
            if (!estimation_done_[0]) break;
            std::vector<Pixel> pixels = edge_pixels_();
            if (pixels.empty()) {  // nothing to render: done at once
                ++next_pass_;
                estimation_done_[edge_pass_] = true;
                while (estimation_done_prefix_ < estimation_done_.size() && estimation_done_[estimation_done_prefix_]) {
                    ++estimation_done_prefix_;
                }
                worked = true;
                continue;
            }
            plan_[edge_pass_].pixels = PixelSet::list(std::move(pixels));
        }
        PassRequest pass = plan_[next_pass_];
        pass.id = static_cast<uint32_t>(next_pass_++);
        in_flight_.emplace(pass.id, pass);
        passes_.push(std::move(pass));
        worked = true;
    }
    if (next_pass_ < plan_.size() && !passes_.can_push()) {
        ++pass_stall_cycles_;
        stalled = true;
    }
    if (estimation_done_prefix_ < plan_.size()) ++estimation_cycles_;

    const auto l = static_cast<size_t>(level_);
    switch (stage_) {
        case Stage::waiting_estimates:
            if (estimation_done_prefix_ >= ready_after_[l]) {
                *level_counters_[l].estimates_ready_cycle = cycle;
                stage_ = Stage::deciding;
                refine_pending_ = RefineCommand{level_, false};
            }
            break;
        case Stage::deciding:
            ++decide_cycles_;
            ++*level_counters_[l].decide_cycles;
            if (failsafe_.can_pop()) {
                FailsafeRequest request = failsafe_.pop();
                if (request.level != level_) throw std::logic_error("scheduler: failsafe request for another level");
                worked = true;
                if (request.needed) {
                    stage_ = Stage::failsafe_pass;
                    failsafe_pass_ = PassRequest{static_cast<uint32_t>(plan_.size()) + failsafe_passes_issued_++, PassKind::failsafe, level_, request.first_sample,
                                                 request.end_sample, PixelSet::list(std::move(request.pixels))};
                } else {
                    stage_ = Stage::finalizing;
                    refine_pending_ = RefineCommand{level_, true};
                }
            }
            break;
        case Stage::failsafe_pass:
            ++failsafe_cycles_;
            ++*level_counters_[l].failsafe_cycles;
            break;
        case Stage::finalizing:
            ++finalize_cycles_;
            ++*level_counters_[l].finalize_cycles;
            if (level_done_.can_pop()) {
                const LevelDone done = level_done_.pop();
                if (done.level != level_) throw std::logic_error("scheduler: completion of another level");
                *level_counters_[l].complete_cycle = cycle;
                if (on_level_done) on_level_done(level_, cycle);
                worked = true;
                if (level_ == lattice_.levels()) {
                    finished_ = true;
                    reconstruction_cycles_ = cycle + 1;
                } else {
                    ++level_;
                    stage_ = Stage::waiting_estimates;
                }
            }
            break;
    }
    if (refine_pending_) {
        if (refine_.can_push()) {
            refine_.push(*refine_pending_);
            refine_pending_.reset();
            worked = true;
        } else {
            stalled = true;
        }
    }
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : UnitState::idle);
}

Unit::Quiet PassScheduler::quiet(uint64_t from) {
    const Quiet busy{from, state(), false};
    if (finished_) return Quiet{UINT64_MAX, UnitState::idle, false};
    if (pass_done_waiting()) return busy;
    if ((failsafe_pass_ || next_pass_ < plan_.size()) && !passes_.full()) return busy;
    switch (stage_) {
        case Stage::waiting_estimates:
            if (estimation_done_prefix_ >= ready_after_[static_cast<size_t>(level_)]) return busy;
            break;
        case Stage::deciding:
            if (failsafe_.can_pop()) return busy;
            break;
        case Stage::failsafe_pass: break;
        case Stage::finalizing:
            if (level_done_.can_pop()) return busy;
            break;
    }
    if (refine_pending_ && !refine_.full()) return busy;
    const bool stalled = failsafe_pass_ || next_pass_ < plan_.size() || refine_pending_;
    return Quiet{UINT64_MAX, stalled ? UnitState::stalled : UnitState::idle, false};  // waits on its links only
}

void PassScheduler::skip(uint64_t n) {
    if (finished_) return;
    const auto l = static_cast<size_t>(level_);
    if (next_pass_ < plan_.size()) pass_stall_cycles_ += n;  // quiet: the pass link is full
    if (estimation_done_prefix_ < plan_.size()) estimation_cycles_ += n;
    switch (stage_) {
        case Stage::waiting_estimates: break;
        case Stage::deciding:
            decide_cycles_ += n;
            *level_counters_[l].decide_cycles += n;
            break;
        case Stage::failsafe_pass:
            failsafe_cycles_ += n;
            *level_counters_[l].failsafe_cycles += n;
            break;
        case Stage::finalizing:
            finalize_cycles_ += n;
            *level_counters_[l].finalize_cycles += n;
            break;
    }
}

std::string PassScheduler::waiting_on() const {
    static const char* kStages[] = {"estimation passes", "the refiner's decisions and the failsafe request",
                                    "the failsafe pass", "the refiner's finalize"};
    std::string out = "level " + std::to_string(level_) + ": " + kStages[static_cast<int>(stage_)];
    out += "; " + std::to_string(in_flight_.size()) + " pass(es) in flight, " +
           std::to_string(plan_.size() - next_pass_) + " to issue";
    return out;
}

}  // namespace hab::ctl

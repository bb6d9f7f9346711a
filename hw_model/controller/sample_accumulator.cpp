#include "hw_model/controller/sample_accumulator.hpp"

#include <cmath>
#include <stdexcept>

namespace hab::ctl {

void declare_parameters(Parameters<AccumulatorConfig>& p) {
    p.whole("max_outstanding", &AccumulatorConfig::max_outstanding, 1, 65536, "read-modify-writes in flight");
}

SampleAccumulator::SampleAccumulator(std::string name, const AccumulatorConfig& config, PyramidStore& store,
                                     Link<Fragment>& fragments, Link<MemRequest>& memory_requests,
                                     Link<MemResponse>& memory_responses, Link<PassDone>& pass_done, StatsScope stats)
    : Unit(std::move(name)),
      store_(store),
      fragments_(fragments),
      requests_(memory_requests),
      responses_(memory_responses),
      pass_done_(pass_done),
      slots_(config.max_outstanding),
      locked_(static_cast<size_t>(store.lattice().padded_pixels()), 0),
      samples_(stats.counter("samples")),
      scatter_writes_(stats.counter("scatter_writes")),
      hazard_stall_cycles_(stats.counter("hazard_stall_cycles")),
      memory_stall_cycles_(stats.counter("memory_stall_cycles")),
      saturations_(stats.counter("saturated_words")),
      nonfinite_(stats.counter("nonfinite_samples_zeroed")) {
    for (uint32_t i = config.max_outstanding; i-- > 0;) free_.push_back(i);
    consumes(fragments_);
    produces(requests_);
    consumes(responses_);
    produces(pass_done_);
}

void SampleAccumulator::on_read(uint32_t tag) {
    Slot& slot = slots_[tag];
    const Fragment& f = slot.fragment;
    Rgb radiance = f.radiance;
    Rgb reflected = f.reflected;
    float depth = f.depth;
    // Radiance a shader returns as NaN or Inf must not poison the pyramid (ALGORITHM.md §8).
    if (!all_finite(radiance) || !all_finite(reflected) || !std::isfinite(depth)) {
        for (int c = 0; c < kChannels; ++c) {
            if (!std::isfinite(radiance[c])) radiance[c] = 0.0f;
            if (!std::isfinite(reflected[c])) reflected[c] = 0.0f;
        }
        if (!std::isfinite(depth)) depth = 0.0f;
        ++nonfinite_;
    }
    const PointRecord& r = store_.running(f.pixel);
    if (r.count != f.sample) throw std::logic_error("accumulator: samples of a point must arrive in index order");
    // Demodulated (ALGORITHM.md §10) the hierarchy's statistics are of D, with Ls summed beside.
    saturations_ += store_.demodulated() ? store_.accumulate(f.pixel, reflected, depth, radiance)
                                         : store_.accumulate(f.pixel, radiance, depth);
    ++samples_;
    const int own = store_.level_of(f.pixel);
    const std::vector<uint32_t>& n = store_.n_per_level();
    const uint32_t count = r.count;
    uint32_t writes = 1;
    writes_.push_back(MemRequest{MemOp::write, store_.running_address(f.pixel), store_.record_bytes(), tag});
    const int levels = static_cast<int>(n.size()) - 1;
    for (int l = own; l <= levels; ++l) {
        if (n[static_cast<size_t>(l)] != count) continue;
        store_.at_level(f.pixel, l) = r;
        writes_.push_back(MemRequest{MemOp::write, store_.level_address(f.pixel, l), store_.record_bytes(), tag});
        ++writes;
        ++scatter_writes_;
    }
    if (own >= 1 && count == store_.localized_count(own)) {
        store_.localized(f.pixel) = r;
        writes_.push_back(MemRequest{MemOp::write, store_.localized_address(f.pixel), store_.record_bytes(), tag});
        ++writes;
        ++scatter_writes_;
    }
    slot.pending_writes = writes;
}

void SampleAccumulator::on_write(uint32_t tag) {
    Slot& slot = slots_[tag];
    if (--slot.pending_writes > 0) return;
    const Fragment& f = slot.fragment;
    locked_[store_.padded_index(f.pixel)] = 0;
    PassProgress& progress = pass(f.pass_id);
    ++progress.retired;
    if (progress.last_seen && progress.retired == progress.received) {
        done_queue_.push_back(PassDone{f.pass_id});
        progress = PassProgress{};
        --open_passes_;
    }
    free_.push_back(tag);
}

void SampleAccumulator::tick(uint64_t cycle) {
    bool worked = false;
    while (responses_.can_pop()) {
        const MemResponse response = responses_.pop();
        if (response.op == MemOp::read) {
            on_read(response.tag);
        } else {
            on_write(response.tag);
        }
        worked = true;
    }
    while (!done_queue_.empty() && pass_done_.can_push()) {
        pass_done_.push(done_queue_.front());
        done_queue_.pop_front();
        worked = true;
    }
    bool memory_stall = false;
    while (!writes_.empty()) {
        if (!requests_.can_push()) {
            memory_stall = true;
            break;
        }
        requests_.push(writes_.front());
        writes_.pop_front();
        worked = true;
    }
    hazard_ = false;
    while (writes_.empty() && fragments_.can_pop() && !free_.empty()) {
        const Fragment& f = fragments_.front();
        const size_t index = store_.padded_index(f.pixel);
        if (locked_[index]) {
            hazard_ = true;
            break;
        }
        if (!requests_.can_push()) {
            memory_stall = true;
            break;
        }
        const uint32_t tag = free_.back();
        free_.pop_back();
        slots_[tag] = Slot{fragments_.pop(), 0};
        const Fragment& g = slots_[tag].fragment;
        locked_[index] = 1;
        PassProgress& progress = pass(g.pass_id);
        if (!progress.open) {
            progress.open = true;
            ++open_passes_;
        }
        ++progress.received;
        progress.last_seen = progress.last_seen || g.last_of_pass;
        requests_.push(MemRequest{MemOp::read, store_.running_address(g.pixel), store_.record_bytes(), tag});
        worked = true;
    }
    if (hazard_) ++hazard_stall_cycles_;
    if (memory_stall) ++memory_stall_cycles_;
    const bool waiting = hazard_ || memory_stall || (fragments_.can_pop() && free_.empty());
    set_state(worked ? UnitState::busy : waiting ? UnitState::stalled
                                                 : (free_.size() == slots_.size() ? UnitState::idle : UnitState::busy));
    if (responses_.head_ready_cycle() <= cycle + 1) stay_awake();  // a response to take next cycle
}

Unit::Quiet SampleAccumulator::quiet(uint64_t from) {
    const Quiet active{from, state(), false};
    if (responses_.can_pop()) return active;
    if (!done_queue_.empty() && !pass_done_.full()) return active;
    bool memory_stall = false, hazard = false;
    if (!writes_.empty()) {
        if (!requests_.full()) return active;
        memory_stall = true;
    } else if (fragments_.can_pop() && !free_.empty()) {
        hazard = locked_[store_.padded_index(fragments_.front().pixel)] != 0;
        if (!hazard && !requests_.full()) return active;
        memory_stall = !hazard;
    }
    hazard_ = hazard;
    quiet_memory_stall_ = memory_stall;
    const bool waiting = hazard || memory_stall || (fragments_.can_pop() && free_.empty());
    return Quiet{UINT64_MAX, waiting ? UnitState::stalled : free_.size() == slots_.size() ? UnitState::idle : UnitState::busy,
                 false};
}

void SampleAccumulator::skip(uint64_t n) {
    if (hazard_) hazard_stall_cycles_ += n;
    if (quiet_memory_stall_) memory_stall_cycles_ += n;
}

std::string SampleAccumulator::waiting_on() const {
    if (!writes_.empty()) {
        return "room in link '" + requests_.name() + "' for " + std::to_string(writes_.size()) + " write(s)";
    }
    if (hazard_) return "a read-modify-write in flight to the same pixel (hazard)";
    if (free_.size() < slots_.size()) {
        return std::to_string(slots_.size() - free_.size()) + " read-modify-write(s) in flight on '" + responses_.name() + "'";
    }
    if (!done_queue_.empty()) return "room in link '" + pass_done_.name() + "'";
    return "fragments on '" + fragments_.name() + "'";
}

}  // namespace hab::ctl

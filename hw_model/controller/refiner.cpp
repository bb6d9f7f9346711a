#include "hw_model/controller/refiner.hpp"

#include <algorithm>
#include <stdexcept>
#include <type_traits>

#include "hw_model/equations.hpp"
#include "hw_model/localization.hpp"

namespace hab::ctl {

void declare_parameters(Parameters<RefinerConfig>& p) {
    p.whole("max_outstanding_points", &RefinerConfig::max_outstanding_points, 1, 65536, "point contexts");
    p.whole("compute_latency_cycles", &RefinerConfig::compute_latency_cycles, 0, kMaxCount,
            "predictor, corrector, criteria (criterion 4 included), decision");
}

using namespace equations;

Refiner::Refiner(std::string name, const RefinerConfig& config, const HierarchicalParams& params, PyramidStore& store,
                 Link<RefineCommand>& commands, Link<MemRequest>& memory_requests, Link<MemResponse>& memory_responses,
                 Link<LocalizedPoint>& localized, Link<LevelDone>& level_done, Link<LevelDone>& level_done_display,
                 StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      params_(params),
      store_(store),
      commands_(commands),
      requests_(memory_requests),
      responses_(memory_responses),
      localized_out_(localized),
      level_done_(level_done),
      level_done_display_(level_done_display),
      constants_(decision_constants<float>(params)),
      word_arithmetic_(store.format().kind != WordKind::fp32),
      contexts_(config.max_outstanding_points),
      localized_(static_cast<size_t>(store.lattice().levels()) + 1),
      points_decided_(stats.counter("points_decided")),
      points_finalized_(stats.counter("points_finalized")),
      memory_stall_cycles_(stats.counter("memory_stall_cycles")),
      output_stall_cycles_(stats.counter("output_stall_cycles")),
      saturations_(stats.counter("saturated_words")) {
    arithmetic_ = WordArithmetic{store.format(), &saturations_};
    for (uint32_t tag = config.max_outstanding_points; tag-- > 0;) free_contexts_.push_back(tag);
    for (int f = 0; f < kPointFlagCount; ++f) {
        flag_counts_[f] = &stats.frame_counter(std::string("points.") + to_string(static_cast<PointFlag>(f)));
    }
    for (size_t r = 0; r < kLocalizationReasons.size(); ++r) {
        reason_counts_[r] = &stats.frame_counter(std::string("localization.reason.") + kLocalizationReasons[r].id);
    }
    for (int l = 0; l <= store.lattice().levels(); ++l) {
        level_localized_.push_back(&stats.frame_counter("level." + std::to_string(l) + ".localized_points"));
    }
    for (size_t part = 0; part < kGeometryParts.size(); ++part) {
        geometry_part_counts_[part] = &stats.frame_counter(std::string("localization.geometry.") + kGeometryParts[part].id);
    }
    if (params_.surface_predictor) surface_predicted_ = &stats.frame_counter("localization.surface_predicted");
    if (params_.shared_zeros) zeros_exempted_ = &stats.frame_counter("localization.zeros_exempted");
    consumes(commands_);
    produces(requests_);
    consumes(responses_);
    produces(localized_out_);
    produces(level_done_);
    produces(level_done_display_);
}

void Refiner::start_context(uint32_t tag, Pixel p) {
    Context& ctx = contexts_[tag];
    ctx = Context{Stage::reading, p, 0, 0};
    const int l = command_.level;
    auto read = [&](uint64_t address, uint32_t bytes) {
        queue_.push_back(MemRequest{MemOp::read, address, bytes, tag});
        ++ctx.pending;
    };
    if (store_.is_edge(p)) read(store_.edge_address(p), PyramidStore::kEdgeRecordBytes);  // its emission sums
    if (command_.finalize) {
        read(store_.localized_address(p), store_.record_bytes());
    } else if (l == 0) {
        read(store_.level_address(p, 0), store_.record_bytes());
    } else {
        const Neighbours nb = store_.neighbours(p);
        const bool estimates = store_.n_per_level()[static_cast<size_t>(l)] > 0;
        if (estimates) read(store_.level_address(p, l), store_.record_bytes());
        for (int j = 0; j < nb.count; ++j) {
            read(store_.value_address(nb.q[j]), store_.value_bytes());
            if (estimates) read(store_.level_address(nb.q[j], l), store_.record_bytes());
        }
        if (params_.geometry_criterion) {  // criterion 4: Z_l(p), and 1/z of p, its neighbours and corners
            read(store_.z_address(p, l), PyramidStore::kZRecordBytes);
            read(store_.iz_address(p), 4);
            for (int j = 0; j < nb.count; ++j) read(store_.iz_address(nb.q[j]), 4);
            Pixel corners[4];
            support_corners(store_.lattice(), p, l, corners);
            for (const Pixel& c : corners) read(store_.iz_address(c), 4);
        }
        if (params_.surface_predictor) {  // n̄ and id of p and of its neighbours, the emitter counts around p
            read(store_.geometry_address(p), kSurfaceBytes);
            for (int j = 0; j < nb.count; ++j) read(store_.geometry_address(nb.q[j]), kSurfaceBytes);
            const Lattice& lattice = store_.lattice();
            for (int y = std::max(0, p.y - 1); y <= std::min(lattice.padded_height() - 1, p.y + 1); ++y) {
                for (int x = std::max(0, p.x - 1); x <= std::min(lattice.padded_width() - 1, p.x + 1); ++x) {
                    read(store_.geometry_address(Pixel{x, y}), kEmitterCountBytes);
                }
            }
        }
        if (store_.demodulated()) read(store_.geometry_address(p), kRemodulationBytes);  // ρ̄ and L̄e
    }
}

void Refiner::decide(Pixel p) {
    if (word_arithmetic_) {
        decide_in<WordReal>(p);
    } else {
        decide_in<float>(p);
    }
}

void Refiner::finalize(Pixel p) {
    if (word_arithmetic_) {
        finalize_in<WordReal>(p);
    } else {
        finalize_in<float>(p);
    }
}

template <class Real>
RgbT<Real> Refiner::in(const RgbT<float>& v) const {
    if constexpr (std::is_same_v<Real, float>) {
        return v;
    } else {
        return {{Real(v[0], &arithmetic_), Real(v[1], &arithmetic_), Real(v[2], &arithmetic_)}};
    }
}

template <class Real>
SampleStatistics<Real> Refiner::in(const SampleStatistics<float>& e) const {
    return SampleStatistics<Real>{e.count, in<Real>(e.sum), in<Real>(e.min), in<Real>(e.max), e.zeros};
}

namespace {

template <class Real>
Rgb out_of(const RgbT<Real>& v) {
    return {{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])}};
}

}  // namespace

template <class Real>
RgbT<Real> Refiner::edge_mean(const RgbT<float>& sum, uint32_t count) const {
    const RgbT<Real> s = in<Real>(sum);
    RgbT<Real> mean;
    for (int c = 0; c < kChannels; ++c) mean[c] = s[c] / static_cast<Real>(count);
    return mean;
}

template <class Real>
Rgb Refiner::own_radiance(Pixel p, const PointRecord& record) {
    const RgbT<Real> sum = in<Real>(record.radiance_sum);
    RgbT<Real> mean;
    for (int c = 0; c < kChannels; ++c) mean[c] = sum[c] / static_cast<Real>(record.count);
    const uint32_t own = store_.edge_own_count(p), edge_samples = store_.emitter_edge_samples();
    if (store_.is_edge(p) && own > 0 && own < edge_samples) {  // the emission term from N_e samples
        const PyramidStore::EdgeRecord& e = store_.edge(p);
        mean = equations::with_edge_emission(mean, edge_mean<Real>(e.own_sum, own), edge_mean<Real>(e.sum, edge_samples));
    }
    return store_.quantize(out_of(mean), saturations_);
}

template <class Real>
void Refiner::decide_in(Pixel p) {
    const int l = command_.level;
    ++points_decided_;
    if (l == 0) {
        const PointRecord& record = store_.at_level(p, 0);
        store_.value(p) = store_.quantize(out_of(estimate_value(in<Real>(record.statistics()))), saturations_);
        if (store_.demodulated()) store_.output(p) = own_radiance<Real>(p, record);
        store_.flag(p) = PointFlag::base;
        ++*flag_counts_[static_cast<int>(PointFlag::base)];
        return;
    }
    const uint32_t n_l = store_.n_per_level()[static_cast<size_t>(l)];
    const Neighbours nb = store_.neighbours(p);
    PointInputs<Real> inputs;
    inputs.k = nb.count;
    for (int j = 0; j < nb.count; ++j) inputs.neighbour_values[j] = in<Real>(store_.value(nb.q[j]));
    inputs.has_estimates = n_l > 0;
    if (inputs.has_estimates) {
        inputs.estimate_p = in<Real>(store_.at_level(p, l).statistics());
        for (int j = 0; j < nb.count; ++j) inputs.estimate_q[j] = in<Real>(store_.at_level(nb.q[j], l).statistics());
    } else {
        for (int j = 0; j < nb.count; ++j) {
            const PointFlag f = store_.flag(nb.q[j]);
            inputs.neighbour_localized |= f == PointFlag::local || f == PointFlag::failsafe;
        }
    }
    equations::GeometryInputs geometry;
    if (params_.geometry_criterion) {
        geometry = geometry_inputs(store_.lattice(), store_.z(p, l), p, l, nb,
                                   [&](Pixel q) { return store_.geometry(q).iz; });
        inputs.geometry = &geometry;
    }
    equations::SurfaceInputs surface;
    if (params_.surface_predictor) {
        surface = surface_inputs(store_.lattice(), p, nb, [&](Pixel q) -> const PixelGeometry& { return store_.geometry(q); });
        inputs.surface = &surface;
    }
    // The thresholds and the valid range are constants of the comparators, exact (an infinite
    // threshold stays infinite), as in float.
    const PointDecision<Real> d = decide_point(inputs, converted<Real>(constants_));
    for (size_t part = 0; part < kGeometryParts.size(); ++part) {
        if (d.geometry_parts & kGeometryParts[part].bit) ++*geometry_part_counts_[part];
    }
    if (d.surface_predicted) ++*surface_predicted_;
    if (d.zeros_exempted) ++*zeros_exempted_;
    if (inputs.has_estimates) store_.corrector(p) = out_of(d.lambda);
    if (d.outcome != PointOutcome::localized) {
        store_.value(p) = store_.quantize(out_of(d.value), saturations_);
        if (store_.demodulated()) {  // L̂ = L̄e + ρ̄ · D̂ (ALGORITHM.md §10)
            const PixelGeometry& g = store_.geometry(p);
            store_.output(p) = store_.quantize(
                out_of(store_.is_edge(p) ? equations::remodulated_with_edge(
                                               edge_mean<Real>(store_.edge(p).sum, store_.emitter_edge_samples()), g.albedo, d.value)
                                         : equations::remodulated(g.emission, g.albedo, d.value)),
                saturations_);
        }
        const PointFlag f = d.outcome == PointOutcome::hierarchical ? PointFlag::hierarchical : PointFlag::interpolated;
        store_.flag(p) = f;
        if (d.surface_predicted) store_.reasons(p) = kSurfacePredictedMark;
        ++*flag_counts_[static_cast<int>(f)];
        return;
    }
    const uint8_t reasons = d.reasons;
    store_.reasons(p) = reasons;
    for (size_t r = 0; r < kLocalizationReasons.size(); ++r) {
        if (reasons & kLocalizationReasons[r].bit) ++*reason_counts_[r];
    }
    ++*level_localized_[static_cast<size_t>(l)];
    localized_[static_cast<size_t>(l)].push_back(p);
    localized_queue_.push_back(LocalizedPoint{l, p, false});
}

template <class Real>
void Refiner::finalize_in(Pixel p) {
    const int l = command_.level;
    ++points_finalized_;
    const PointRecord& record = store_.localized(p);
    store_.value(p) = store_.quantize(out_of(estimate_value(in<Real>(record.statistics()))), saturations_);
    if (store_.demodulated()) store_.output(p) = own_radiance<Real>(p, record);
    const bool enough = store_.n_per_level()[static_cast<size_t>(l)] >= static_cast<uint32_t>(params_.n_fail);
    store_.flag(p) = enough ? PointFlag::local : PointFlag::failsafe;
    ++*flag_counts_[static_cast<int>(store_.flag(p))];
}

void Refiner::compute(Context& ctx, uint32_t tag) {
    if (command_.finalize) {
        finalize(ctx.pixel);
    } else {
        decide(ctx.pixel);
    }
    queue_.push_back(MemRequest{MemOp::write, store_.value_address(ctx.pixel), store_.value_bytes(), tag});
    ctx.stage = Stage::writing;
    ctx.pending = 1;
    if (store_.demodulated()) {  // L̂ beside D̂
        queue_.push_back(MemRequest{MemOp::write, store_.output_address(ctx.pixel), store_.value_bytes(), tag});
        ++ctx.pending;
    }
}

void Refiner::tick(uint64_t cycle) {
    bool worked = false;
    bool stalled = false;
    if (!active_) {
        if (!commands_.can_pop()) {
            set_state(UnitState::idle);
            return;
        }
        command_ = commands_.pop();
        active_ = true;
        work_ = command_.finalize ? localized_[static_cast<size_t>(command_.level)]
                                  : store_.lattice().new_points(command_.level);
        next_ = 0;
        retired_ = 0;
        end_sent_ = false;
        done_sent_[0] = done_sent_[1] = false;
        worked = true;
    }
    while (responses_.can_pop()) {
        const MemResponse r = responses_.pop();
        Context& ctx = contexts_[r.tag];
        if (--ctx.pending > 0) continue;
        if (ctx.stage == Stage::reading) {
            ctx.stage = Stage::computing;
            ctx.ready_cycle = cycle + config_.compute_latency_cycles;
            ++computing_;
            computing_order_.emplace_back(ctx.ready_cycle, r.tag);
        } else {
            ctx.stage = Stage::free;
            free_contexts_.push_back(r.tag);
            ++retired_;
        }
        worked = true;
    }
    // The contexts due compute in tag order; each one still waiting notes progress.
    due_.clear();
    while (!computing_order_.empty() && computing_order_.front().first <= cycle) {
        due_.push_back(computing_order_.front().second);
        computing_order_.pop_front();
    }
    if (due_.size() > 1) std::sort(due_.begin(), due_.end());
    for (const uint32_t tag : due_) {
        --computing_;
        compute(contexts_[tag], tag);
        worked = true;
    }
    if (computing_ > 0) note_progress(computing_);
    while (!localized_queue_.empty() && localized_out_.can_push()) {
        localized_out_.push(localized_queue_.front());
        localized_queue_.pop_front();
        worked = true;
    }
    if (!localized_queue_.empty()) {
        ++output_stall_cycles_;
        stalled = true;
    }
    while (!queue_.empty() && requests_.can_push()) {
        requests_.push(queue_.front());
        queue_.pop_front();
        worked = true;
    }
    if (!queue_.empty()) {
        ++memory_stall_cycles_;
        stalled = true;
    }
    while (next_ < work_.size() && !free_contexts_.empty() && queue_.size() < 16) {
        const uint32_t tag = free_contexts_.back();
        free_contexts_.pop_back();
        start_context(tag, work_[next_++]);
        worked = true;
    }
    if (retired_ == work_.size() && queue_.empty() && localized_queue_.empty()) {
        if (!command_.finalize) {
            if (!end_sent_ && localized_out_.can_push()) {
                localized_out_.push(LocalizedPoint{command_.level, Pixel{}, true});
                end_sent_ = true;
                worked = true;
            }
            if (end_sent_) active_ = false;
        } else {
            if (!done_sent_[0] && level_done_.can_push()) {
                level_done_.push(LevelDone{command_.level});
                done_sent_[0] = true;
                worked = true;
            }
            if (!done_sent_[1] && level_done_display_.can_push()) {
                level_done_display_.push(LevelDone{command_.level});
                done_sent_[1] = true;
                worked = true;
            }
            if (done_sent_[0] && done_sent_[1]) active_ = false;
        }
        if (active_) stalled = true;
    }
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : UnitState::busy);
    if (responses_.head_ready_cycle() <= cycle + 1) stay_awake();  // a response to take next cycle
}

Unit::Quiet Refiner::quiet(uint64_t from) {
    const Quiet active{from, state(), false};
    if (!active_) return Quiet{commands_.can_pop() ? from : UINT64_MAX, UnitState::idle, false};
    if (responses_.can_pop()) return active;
    uint64_t until = UINT64_MAX;
    if (!computing_order_.empty()) {
        if (computing_order_.front().first <= from) return active;
        until = computing_order_.front().first;
    }
    if (!localized_queue_.empty() && !localized_out_.full()) return active;
    if (!queue_.empty() && !requests_.full()) return active;
    if (next_ < work_.size() && !free_contexts_.empty() && queue_.size() < 16) return active;
    if (retired_ == work_.size() && queue_.empty() && localized_queue_.empty()) {
        if (!command_.finalize) {
            if (end_sent_ || !localized_out_.full()) return active;
        } else if ((done_sent_[0] && done_sent_[1]) || (!done_sent_[0] && !level_done_.full()) ||
                   (!done_sent_[1] && !level_done_display_.full())) {
            return active;
        }
    }
    const bool stalled = !localized_queue_.empty() || !queue_.empty() ||
                         (retired_ == work_.size() && queue_.empty() && localized_queue_.empty());
    return Quiet{until, stalled ? UnitState::stalled : UnitState::busy, computing_ > 0};
}

void Refiner::skip(uint64_t n) {
    if (!active_) return;
    note_progress(n * computing_);  // each computing context notes progress every cycle it waits
    if (!localized_queue_.empty()) output_stall_cycles_ += n;
    if (!queue_.empty()) memory_stall_cycles_ += n;
}

std::string Refiner::waiting_on() const {
    if (!active_) return "a refine command on '" + commands_.name() + "'";
    return std::string(command_.finalize ? "finalizing" : "deciding") + " level " + std::to_string(command_.level) + ": " +
           std::to_string(retired_) + " of " + std::to_string(work_.size()) + " points retired, " +
           std::to_string(queue_.size()) + " request(s) queued for '" + requests_.name() + "'";
}

}  // namespace hab::ctl

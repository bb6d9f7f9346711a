#pragma once
// PassScheduler: issues the renderer's passes and sequences the levels.
//
// Estimation passes, by policy (drawn_l = max over l' >= l of N_l'):
// - sample-major (fewest geometry submissions): samples [drawn_(l+1), drawn_l) over Λ_l for
//   l = m … 0 — at most m + 1 passes, drawn_0 submissions; every level waits for all of them.
// - level-major (each level complete as early as possible, for progressive display): samples
//   [0, drawn_l) over Δ_l (a pixel mask for l >= 1) for l = 0 … m; level l can be refined once
//   the passes of levels 0 … l are in.
// Then, coarse to fine, for each level: refine (decide) -> the FailsafeRequester's masked pass
// when one is needed -> finalize; the next level starts when this one is complete.
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

enum class SchedulePolicy : uint8_t { sample_major, level_major };
const char* to_string(SchedulePolicy policy);
// "sample-major" | "level-major"; throws std::invalid_argument naming the known ones.
SchedulePolicy parse_schedule_policy(const std::string& name);

class PassScheduler : public Unit {
public:
    // `primary_spp` > 0: first a primary pass of that many samples over the whole image
    // (ALGORITHM.md §9), whose completion (the Z pyramid built) comes on `geometry_done`; no
    // level is refined before it.
    PassScheduler(std::string name, SchedulePolicy policy, const Lattice& lattice, const std::vector<uint32_t>& drawn_per_level,
                  uint32_t primary_spp, Link<PassRequest>& passes, Link<RefineCommand>& refine, Link<PassDone>& pass_done,
                  Link<PassDone>* geometry_done, Link<FailsafeRequest>& failsafe, Link<LevelDone>& level_done,
                  StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return finished_; }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;
    bool finished() const { return finished_; }
    bool pass_done_waiting() const { return pass_done_.can_pop() || (geometry_done_ != nullptr && geometry_done_->can_pop()); }
    int levels_complete() const { return level_; }
    // Emitter edges (docs/design.md): right after the primary pass, once it is done, a primary
    // pass of `samples` samples over the pixels `edge_pixels()` returns (read off the finished
    // G-buffer); no level is refined before it. Call before the first tick; returns its pass id.
    uint32_t add_emitter_edge_pass(uint32_t samples, std::function<std::vector<Pixel>()> edge_pixels);

    // Called at every pass boundary: the pass whose samples are all in the pyramid.
    std::function<void(const PassRequest& pass, uint64_t cycle)> on_pass_done;
    // Called when a level is complete (L̂ of all of Λ_l written).
    std::function<void(int level, uint64_t cycle)> on_level_done;

private:
    enum class Stage : uint8_t { waiting_estimates, deciding, failsafe_pass, finalizing };
    static constexpr size_t kNoEdgePass = SIZE_MAX;
    size_t edge_pass_ = kNoEdgePass;  // its index in plan_
    std::function<std::vector<Pixel>()> edge_pixels_;

    const Lattice& lattice_;
    Link<PassRequest>& passes_;
    Link<RefineCommand>& refine_;
    Link<PassDone>& pass_done_;
    Link<PassDone>* geometry_done_;
    Link<FailsafeRequest>& failsafe_;
    Link<LevelDone>& level_done_;

    std::vector<PassRequest> plan_;
    std::vector<size_t> ready_after_;  // per level: estimation passes that must be in first
    size_t next_pass_ = 0;
    std::vector<bool> estimation_done_;
    size_t estimation_done_prefix_ = 0;
    std::map<uint32_t, PassRequest> in_flight_;
    std::optional<PassRequest> failsafe_pass_;  // waiting for room on the pass link
    uint32_t failsafe_passes_issued_ = 0;  // failsafe ids follow the estimation plan's
    std::optional<RefineCommand> refine_pending_;

    int level_ = 0;  // the level being reconstructed (levels below it are complete)
    Stage stage_ = Stage::waiting_estimates;
    bool finished_ = false;

    uint64_t& estimation_cycles_;
    uint64_t& decide_cycles_;
    uint64_t& failsafe_cycles_;
    uint64_t& finalize_cycles_;
    uint64_t& reconstruction_cycles_;
    uint64_t& pass_stall_cycles_;
    struct LevelCounters {
        uint64_t* estimates_ready_cycle;
        uint64_t* decide_cycles;
        uint64_t* failsafe_cycles;
        uint64_t* finalize_cycles;
        uint64_t* complete_cycle;
    };
    std::vector<LevelCounters> level_counters_;
};

}  // namespace hab::ctl

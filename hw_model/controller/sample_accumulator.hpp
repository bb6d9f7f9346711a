#pragma once
// SampleAccumulator: a read-modify-write of the pyramid record per incoming sample (count,
// per-channel Σ in the word format, min, max, depth min/max) and, when the record's count
// reaches a prefix count N_l of a level l >= level(p), the scatter of the record to level
// l's store — the paper's in-place hierarchical distribution of sample values (its figure 3):
// one stream of samples serves every level at once. At the localized count max(N_l, N_fail)
// of p's own level the record is scattered to the localized store as well.
//
// A fragment whose pixel has a read-modify-write in flight waits (a hazard stall) so that the
// samples of a point are added in index order.
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/fifo.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

struct AccumulatorConfig {
    uint32_t max_outstanding = 64;  // read-modify-writes in flight
};
void declare_parameters(Parameters<AccumulatorConfig>& p);

class SampleAccumulator : public Unit {
public:
    SampleAccumulator(std::string name, const AccumulatorConfig& config, PyramidStore& store, Link<Fragment>& fragments,
                      Link<MemRequest>& memory_requests, Link<MemResponse>& memory_responses, Link<PassDone>& pass_done,
                      StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return free_.size() == slots_.size() && open_passes_ == 0 && done_queue_.empty(); }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

private:
    struct Slot {
        Fragment fragment;
        uint32_t pending_writes = 0;
    };
    struct PassProgress {
        uint64_t received = 0;
        uint64_t retired = 0;
        bool last_seen = false;
        bool open = false;  // a fragment of it came in and it is not complete yet
    };

    void on_read(uint32_t tag);
    void on_write(uint32_t tag);

    PyramidStore& store_;
    Link<Fragment>& fragments_;
    Link<MemRequest>& requests_;
    Link<MemResponse>& responses_;
    Link<PassDone>& pass_done_;

    std::vector<Slot> slots_;
    std::vector<uint32_t> free_;
    std::vector<uint8_t> locked_;  // per padded pixel: a read-modify-write in flight
    PassProgress& pass(uint32_t id) {
        if (id >= passes_.size()) passes_.resize(static_cast<size_t>(id) + 1);
        return passes_[id];
    }

    Fifo<MemRequest> writes_;  // writes waiting for the request link
    std::vector<PassProgress> passes_;  // by pass id (ids are dense: the plan's, then failsafe)
    size_t open_passes_ = 0;
    std::deque<PassDone> done_queue_;
    std::vector<uint32_t> localized_count_;
    bool hazard_ = false;
    bool quiet_memory_stall_ = false;  // of the current quiet stretch (and hazard_)

    uint64_t& samples_;
    uint64_t& scatter_writes_;
    uint64_t& hazard_stall_cycles_;
    uint64_t& memory_stall_cycles_;
    uint64_t& saturations_;
    uint64_t& nonfinite_;
};

}  // namespace hab::ctl

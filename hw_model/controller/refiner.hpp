#pragma once
// Refiner: per new point of a level, the predictor, the corrector, the criteria of ALGORITHM.md
// §5 (and §9's criterion 4 from the Z pyramid when it is on) and the decision, through the
// shared decision step (hw_model/localization.hpp) in float on the words read from the pyramid,
// so that with fp32 words it is the golden model's fp32 path bit for bit. Localized points go
// to the FailsafeRequester; after their masked pass (if any) a finalize command writes their
// L̂. Demodulated (§10) the records hold D with Ls beside, and it writes the output L̂ (own
// mean Ls, or L̄e + ρ̄ · D̂ from the G-buffer) beside D̂.
//
// Each point is a context: it reads its records (level-l records of p and its neighbours,
// L̂ of the neighbours), waits compute_latency_cycles, writes L̂ and the flag.
#include <cstdint>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/fifo.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"
#include "hw_model/controller/word_arithmetic.hpp"
#include "hw_model/golden_model.hpp"

namespace hab::ctl {

struct RefinerConfig {
    uint32_t max_outstanding_points = 16;
    uint32_t compute_latency_cycles = 8;  // predictor, corrector, criteria, decision
};
void declare_parameters(Parameters<RefinerConfig>& p);

class Refiner : public Unit {
public:
    Refiner(std::string name, const RefinerConfig& config, const HierarchicalParams& params, PyramidStore& store,
            Link<RefineCommand>& commands, Link<MemRequest>& memory_requests, Link<MemResponse>& memory_responses,
            Link<LocalizedPoint>& localized, Link<LevelDone>& level_done, Link<LevelDone>& level_done_display,
            StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return !active_; }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

private:
    enum class Stage : uint8_t { free, reading, computing, writing };
    struct Context {
        Stage stage = Stage::free;
        Pixel pixel;
        uint32_t pending = 0;
        uint64_t ready_cycle = 0;
    };

    void start_context(uint32_t tag, Pixel p);
    void compute(Context& ctx, uint32_t tag);
    // In float for fp32 words, else in WordReal (every result rounded to the word format).
    void decide(Pixel p);
    void finalize(Pixel p);
    template <class Real>
    void decide_in(Pixel p);
    template <class Real>
    void finalize_in(Pixel p);
    template <class Real>
    RgbT<Real> in(const RgbT<float>& v) const;
    template <class Real>
    SampleStatistics<Real> in(const SampleStatistics<float>& e) const;
    // Demodulated: the mean of the point's own Ls of a record, in the word format.
    template <class Real>
    Rgb own_radiance(Pixel p, const PointRecord& record);  // with an emitter edge's emission term
    template <class Real>
    RgbT<Real> edge_mean(const RgbT<float>& sum, uint32_t count) const;
    static constexpr uint32_t kRemodulationBytes = 24;  // ρ̄ and L̄e of a G-buffer record
    static constexpr uint32_t kSurfaceBytes = 16;       // n̄ and id of a G-buffer record (the surface predictor)
    static constexpr uint32_t kEmitterCountBytes = 4;   // its emitter sample count (the surface predictor)

    RefinerConfig config_;
    HierarchicalParams params_;
    PyramidStore& store_;
    Link<RefineCommand>& commands_;
    Link<MemRequest>& requests_;
    Link<MemResponse>& responses_;
    Link<LocalizedPoint>& localized_out_;
    Link<LevelDone>& level_done_;
    Link<LevelDone>& level_done_display_;

    DecisionConstants<float> constants_;  // T1, T2, L_max as the comparators hold them
    bool word_arithmetic_;        // the words are not fp32: compute in WordReal
    WordArithmetic arithmetic_;   // their format, counting into saturations_

    bool active_ = false;
    RefineCommand command_;
    std::vector<Pixel> work_;
    size_t next_ = 0;
    size_t retired_ = 0;
    std::vector<Context> contexts_;
    uint32_t computing_ = 0;  // contexts in Stage::computing
    // Their (ready cycle, tag) in the order they started computing: the ready cycles are
    // non-decreasing (one latency for all), so the due ones are a prefix.
    Fifo<std::pair<uint64_t, uint32_t>> computing_order_;
    std::vector<uint32_t> due_;  // scratch: the tags due this cycle
    std::vector<uint32_t> free_contexts_;
    Fifo<MemRequest> queue_;
    Fifo<LocalizedPoint> localized_queue_;
    std::vector<std::vector<Pixel>> localized_;  // per level
    bool end_sent_ = false;
    bool done_sent_[2] = {false, false};

    uint64_t& points_decided_;
    uint64_t& points_finalized_;
    uint64_t& memory_stall_cycles_;
    uint64_t& output_stall_cycles_;
    uint64_t& saturations_;
    uint64_t* flag_counts_[kPointFlagCount];
    uint64_t* reason_counts_[kLocalizationReasons.size()];
    std::vector<uint64_t*> level_localized_;
    uint64_t* geometry_part_counts_[kGeometryParts.size()];
    uint64_t* surface_predicted_ = nullptr;  // registered with the surface predictor on
    uint64_t* zeros_exempted_ = nullptr;     // registered with the shared-zeros exemption on
};

}  // namespace hab::ctl

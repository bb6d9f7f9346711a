#pragma once
// RendererPort: the renderer as a source. For each pass request it calls Renderer::shade
// (in chunks that bound the memory of one result) and streams the sample fragments in
// sample-major order (sample i over every pixel of the pass, then i + 1: one geometry
// submission per sample index, as an accumulation buffer renders) at fragments_per_cycle,
// after submission_setup_cycles per submission. Demodulated, each fragment carries D beside
// Ls; a primary pass (ALGORITHM.md §9) calls Renderer::primary and streams its samples the
// same way on the primary-fragment link.
#include <cstdint>
#include <optional>
#include <string>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"
#include "hw_model/renderer.hpp"

namespace hab::ctl {

struct RendererPortConfig {
    uint32_t fragments_per_cycle = 4;
    uint32_t submission_setup_cycles = 64;  // per geometry submission (one sample index of a pass)
};
void declare_parameters(Parameters<RendererPortConfig>& p);

class RendererPort : public Unit {
public:
    // `primary_fragments` may be null when no primary pass is ever asked for.
    RendererPort(std::string name, const RendererPortConfig& config, Renderer& renderer, const Lattice& lattice,
                 Link<PassRequest>& requests, Link<Fragment>& fragments, Link<PrimaryFragment>* primary_fragments,
                 bool reflected, StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return !pass_; }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

private:
    void load_chunk();

    RendererPortConfig config_;
    Renderer& renderer_;
    const Lattice& lattice_;
    Link<PassRequest>& requests_;
    Link<Fragment>& fragments_;
    Link<PrimaryFragment>* primary_fragments_;
    bool reflected_;

    bool full() const;      // the pass's output link is full
    bool can_push() const;  // it takes another item this cycle (capacity and bandwidth)

    std::optional<PassRequest> pass_;
    ShadeResult chunk_;
    PrimaryResult primary_chunk_;
    uint32_t chunk_end_ = 0;   // samples [chunk_.first_sample, chunk_end_) are in chunk_
    uint32_t sample_ = 0;      // the submission being streamed
    size_t pixel_ = 0;         // next pixel of it
    uint32_t setup_left_ = 0;  // setup cycles still due before the submission streams

    uint64_t& passes_;
    uint64_t& estimation_passes_;
    uint64_t& failsafe_passes_;
    uint64_t& primary_passes_;
    uint64_t& submissions_;
    uint64_t& fragments_sent_;
    uint64_t& setup_cycles_;
    uint64_t& stall_cycles_;
};

}  // namespace hab::ctl

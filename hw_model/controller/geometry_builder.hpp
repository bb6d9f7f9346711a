#pragma once
// GeometryBuilder: the hierarchical Z-buffer under the accumulation buffer (ALGORITHM.md §9,
// the paper's section 5.3). It takes the primary pass's fragments and
//  1. accumulates them per pixel, a read-modify-write of the pixel's G-buffer record each (in
//     sample order: a fragment whose pixel has one in flight waits), and at the N_g-th sample
//     writes the pixel's aggregates (zmin, zmax, 1/z, n̄, id, ρ̄, L̄e) and its 1/z word;
//  2. builds Z_m(p) for p ∈ Δ_m by streaming the G-buffer in raster order once (a three-row
//     line buffer holds the support of a row's points), writing one Z record per point; the
//     same stream gives the emitter-edge pixels (a pixel's and its neighbours' emitter counts
//     are in the line buffer), so with emitter edges it runs without the Z pyramid too;
//  3. builds Z_l(p), p ∈ Δ_l, for l = m-1 … 1 from the Z_(l+1) records of its children (reads
//     of up to four records, one write);
// then reports the primary pass done. Every record goes through the pyramid memory, so its
// cycles and traffic are counted. The arithmetic is hw_model/geometry.cpp's (float).
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/fifo.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

// GeometryBuilder (ALGORITHM.md §9): the G-buffer and the Z pyramid.
struct GeometryConfig {
    uint32_t max_outstanding = 64;        // read-modify-writes, or points being built, in flight
    uint32_t compute_latency_cycles = 4;  // one aggregate (a pixel's finish, a Z_l record)
};
void declare_parameters(Parameters<GeometryConfig>& p);

class GeometryBuilder : public Unit {
public:
    GeometryBuilder(std::string name, const GeometryConfig& config, PyramidStore& store, uint32_t primary_spp,
                    Link<PrimaryFragment>& fragments, Link<MemRequest>& memory_requests,
                    Link<MemResponse>& memory_responses, Link<PassDone>& done, StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    // Emitter edges (docs/design.md): the primary pass's G-buffer is streamed once (the edge
    // pixels are read off it: the scheduler's list is ready when that pass is reported), and
    // the fragments of pass `pass_id` go to the edge pixels' emission records instead of the
    // G-buffer, that pass reported without a stream or a Z build.
    void set_edge_pass(uint32_t pass_id) { edge_pass_id_ = pass_id; }
    bool done() const override {
        return phase_ == Phase::accumulate && free_.size() == slots_.size() && !last_seen_ && queue_.empty();
    }

private:
    enum class Phase : uint8_t { accumulate, stream_finest, combine, report };
    struct Slot {  // a fragment's read-modify-write
        PrimaryFragment fragment;
        uint32_t pending_writes = 0;
    };
    struct Job {  // a Z_l(p) record being built from its children
        Pixel pixel;
        uint32_t pending = 0;
        bool computing = false;
        uint64_t ready = 0;
    };

    static constexpr uint32_t kWriteTag = UINT32_MAX;  // a write whose response only counts
    static constexpr uint32_t kStreamTagBase = 1u << 30;  // + row: a read of the streamed G-buffer

    void accumulate_tick();
    void on_fragment_read(uint32_t tag);
    void on_fragment_write(uint32_t tag);
    void stream_tick(uint64_t cycle);
    void combine_tick(uint64_t cycle);
    void start_combine_level(int level);
    void write(uint64_t address, uint32_t bytes);

    GeometryConfig config_;
    PyramidStore& store_;
    const Lattice& lattice_;
    uint32_t primary_spp_;
    Link<PrimaryFragment>& fragments_;
    Link<MemRequest>& requests_;
    Link<MemResponse>& responses_;
    Link<PassDone>& done_;

    Phase phase_ = Phase::accumulate;
    uint32_t pass_id_ = 0;
    uint32_t edge_pass_id_ = UINT32_MAX;
    bool is_edge_fragment(const PrimaryFragment& f) const { return f.pass_id == edge_pass_id_; }
    // Accumulation.
    std::vector<Slot> slots_;
    std::vector<uint32_t> free_;
    std::vector<uint8_t> locked_;
    uint64_t received_ = 0, retired_ = 0;
    bool last_seen_ = false;
    // Streaming the G-buffer (level m): rows read completely, the next read, the next point.
    std::vector<uint32_t> row_reads_left_;
    uint32_t rows_complete_ = 0;
    size_t next_read_ = 0;
    size_t next_point_ = 0;
    uint32_t stream_reads_in_flight_ = 0;
    std::vector<Pixel> points_;  // Δ_l of the level being built, raster order
    Fifo<std::pair<uint64_t, Pixel>> computing_;  // (ready cycle, point) of level m
    // Combining (levels m-1 … 1).
    int level_ = 0;
    std::vector<Job> jobs_;
    std::vector<uint32_t> free_jobs_;
    size_t jobs_done_ = 0;
    Fifo<MemRequest> queue_;
    uint64_t writes_in_flight_ = 0;

    uint64_t& fragments_in_;
    uint64_t& pixel_records_;
    uint64_t& z_records_;
    uint64_t& hazard_stall_cycles_;
    uint64_t& memory_stall_cycles_;
    uint64_t& accumulate_cycles_;
    uint64_t& build_cycles_;
};

}  // namespace hab::ctl

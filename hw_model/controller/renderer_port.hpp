#pragma once
// RendererPort: the renderer as a source. For each pass request it calls Renderer::shade
// (in chunks that bound the memory of one result) and streams the sample fragments in
// sample-major order (sample i over every pixel of the pass, then i + 1: one geometry
// submission per sample index, as an accumulation buffer renders) at fragments_per_cycle,
// after submission_setup_cycles per submission. Demodulated, each fragment carries D beside
// Ls; a primary pass (ALGORITHM.md §9) calls Renderer::primary and streams its samples the
// same way on the primary-fragment link.
//
// order "tile" (a tile-based rasterizer's order, docs/controller.md#tile-order): the samples of a
// pass are taken in groups of tile_samples; a group's submissions are set up (binned) first,
// then its fragments stream tile by tile (tiles of tile_points x tile_points points of the
// pass's own target: the level's lattice, or full-resolution pixels for a pixel list), within a
// tile sample by sample. A point's samples still arrive in index order, so the pyramid's values
// are those of sample-major order bit for bit; only the order across points changes.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"
#include "hw_model/renderer.hpp"

namespace hab::ctl {

struct RendererPortConfig {
    uint32_t fragments_per_cycle = 4;
    uint32_t submission_setup_cycles = 64;  // per geometry submission (one sample index of a pass)
    std::string order = "sample";           // or "tile"
    uint32_t tile_points = 16;              // a tile's side, in points of the pass's target
    uint32_t tile_samples = 16;             // samples of a group in tile order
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
    void load_chunk(uint32_t begin);
    void start_group(uint32_t begin);  // tile order: the next group of samples
    void sort_into_tiles(const std::vector<Pixel>& pixels, int stride);
    bool tiled() const { return tiled_; }
    uint32_t next_unloaded() const { return tiled_ ? group_begin_ : sample_; }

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
    // Tile order: the chunk's pixel indices tile by tile, where each tile starts, the tile and
    // the group of samples being streamed.
    bool tiled_ = false;
    std::vector<size_t> tile_pixels_;
    std::vector<size_t> tile_start_;
    size_t tile_ = 0;
    uint32_t group_begin_ = 0;
    uint32_t group_end_ = 0;
    std::vector<std::pair<uint64_t, size_t>> tile_keys_;  // scratch of sort_into_tiles

    uint64_t& passes_;
    uint64_t& estimation_passes_;
    uint64_t& failsafe_passes_;
    uint64_t& primary_passes_;
    uint64_t& submissions_;
    uint64_t& fragments_sent_;
    uint64_t& setup_cycles_;
    uint64_t& stall_cycles_;
    uint64_t* tiles_ = nullptr;  // renderer.tiles, registered in tile order only (sample order's stats unchanged)
};

}  // namespace hab::ctl

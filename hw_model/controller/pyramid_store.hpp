#pragma once
// The contents of the pyramid memory (the functional side of PyramidMemory): per point the
// running record of its samples, the records scattered at each prefix count N_l (one store
// per level, figure 3 of the paper), the record at the localized count max(N_l, N_fail), and
// the reconstruction L̂ with its flag. Also the address map the timing model uses.
#include <array>
#include <cstdint>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/geometry.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/pyramid_snapshot.hpp"
#include "hw_model/sample_statistics.hpp"
#include "hw_model/controller/word_format.hpp"

namespace hab::ctl {

// One pyramid word group: count, per-channel Σ, min and max (in the word format), and the
// minimum and maximum depth of the shading passes' samples (fp32). Demodulated (ALGORITHM.md
// §10) the statistics are of D, and the record holds the sum of the point's own Ls beside.
struct PointRecord {
    uint32_t count = 0;
    Rgb sum{};
    Rgb min{};
    Rgb max{};
    float depth_min = 0.0f;
    float depth_max = 0.0f;
    Rgb radiance_sum{};  // demodulated only
    uint32_t zeros = 0;  // samples 0 in every channel (a word of its own with RecordLayout::zero_count)

    SampleStatistics<float> statistics() const { return SampleStatistics<float>{count, sum, min, max, zeros}; }
};

// The address map's layout (memory.record_*): the values are the same in every layout; only
// the bytes of a record and the addresses change.
struct RecordLayout {
    // Each record carries the 8 bytes of depth min/max of the model's first layout (nothing
    // reads them: criterion 4 reads the Z pyramid).
    bool depth_words = true;
    // Each record carries the per-channel min and max (6 words) the radiance criteria read; an
    // accumulation buffer (m = 0: no decisions) needs only the count and the sums.
    bool min_max = true;
    // Every per-pixel region (running and localized records, values, output, G-buffer, 1/z) in
    // level order: the points of Λ_0 first, then those of Λ_1 \ Λ_0, …, so that the per-pixel
    // data of a level's own points is one slice of each region (level_ranges); else raster order.
    bool level_order = false;
    // Each record carries a 4-byte count of its all-zero samples, which criterion 3's
    // shared-zeros exemption reads (HierarchicalParams::shared_zeros).
    bool zero_count = false;
};

class PyramidStore {
public:
    // `demodulated`: records hold Ls beside D and the output L̂ is a region of its own;
    // `geometry`: the G-buffer of the primary passes and the Z pyramid (ALGORITHM.md §9);
    // `layout`: what a record holds and the order of the per-pixel regions (RecordLayout).
    PyramidStore(const Lattice& lattice, const WordFormat& format, const std::vector<uint32_t>& n_per_level,
                 uint32_t n_fail, bool demodulated = false, bool geometry = false, RecordLayout layout = {});

    const Lattice& lattice() const { return lattice_; }
    const WordFormat& format() const { return format_; }
    const std::vector<uint32_t>& n_per_level() const { return n_; }
    uint32_t localized_count(int level) const { return localized_count_[static_cast<size_t>(level)]; }

    // Adds one sample to p's running record in the word format (quantize after each add):
    // `value` to the statistics (Ls, or D when demodulated), `radiance` (Ls) beside them when
    // demodulated. Returns the number of words that saturated.
    uint32_t accumulate(Pixel p, const Rgb& value, float depth, const Rgb& radiance = {});
    bool demodulated() const { return demodulated_; }
    bool has_z_pyramid() const { return z_pyramid_; }

    int level_of(Pixel p) const { return lattice_.level_of(p); }
    size_t level_index(Pixel p, int level) const { return lattice_.level_index(p, level); }
    size_t padded_index(Pixel p) const {
        return static_cast<size_t>(p.y) * padded_width_ + static_cast<size_t>(p.x);
    }
    // The index of p in the per-pixel regions of the address map: raster or level order.
    size_t address_index(Pixel p) const {
        const size_t i = padded_index(p);
        return address_rank_.empty() ? i : address_rank_[i];
    }

    Neighbours neighbours(Pixel p) const { return lattice_.neighbours(p); }

    PointRecord& running(Pixel p) { return running_[lattice_.padded_index(p)]; }
    const PointRecord& running(Pixel p) const { return running_[lattice_.padded_index(p)]; }
    PointRecord& at_level(Pixel p, int level) { return level_[static_cast<size_t>(level)][level_index(p, level)]; }
    const PointRecord& at_level(Pixel p, int level) const { return level_[static_cast<size_t>(level)][level_index(p, level)]; }
    bool has_level_store(int level) const { return !level_[static_cast<size_t>(level)].empty(); }
    PointRecord& localized(Pixel p) { return localized_[lattice_.padded_index(p)]; }
    const PointRecord& localized(Pixel p) const { return localized_[lattice_.padded_index(p)]; }
    Rgb& value(Pixel p) { return value_[lattice_.padded_index(p)]; }
    const Rgb& value(Pixel p) const { return value_[lattice_.padded_index(p)]; }
    PointFlag& flag(Pixel p) { return flag_[lattice_.padded_index(p)]; }
    PointFlag flag(Pixel p) const { return flag_[lattice_.padded_index(p)]; }
    uint8_t& reasons(Pixel p) { return reasons_[lattice_.padded_index(p)]; }
    // λ of a decided point of a level >= 1 with N_l > 0 (kept for dumps; no memory traffic).
    Rgb& corrector(Pixel p) { return corrector_[lattice_.padded_index(p)]; }
    const Rgb& corrector(Pixel p) const { return corrector_[lattice_.padded_index(p)]; }

    // Demodulated: L̂ as output (the scan-out reads it), while value() holds D̂ for the predictors.
    Rgb& output(Pixel p) { return demodulated_ ? output_[lattice_.padded_index(p)] : value(p); }
    const Rgb& output(Pixel p) const { return demodulated_ ? output_[lattice_.padded_index(p)] : value(p); }
    uint64_t output_address(Pixel p) const {
        return demodulated_ ? output_base_ + address_index(p) * uint64_t{value_bytes_} : value_address(p);
    }

    // The G-buffer (per pixel: the primary samples' accumulator, then its PixelGeometry), 1/z
    // per pixel as the refiner reads it, and Z_l(p) (fp32 words, ALGORITHM.md §9).
    PixelGeometryAccumulator& geometry_accumulator(Pixel p) { return geometry_accumulators_[lattice_.padded_index(p)]; }
    PixelGeometry& geometry(Pixel p) { return geometry_[lattice_.padded_index(p)]; }
    const PixelGeometry& geometry(Pixel p) const { return geometry_[lattice_.padded_index(p)]; }
    const std::vector<PixelGeometry>& all_geometry() const { return geometry_; }
    ZAggregate& z(Pixel p, int level) { return z_.levels[static_cast<size_t>(level)][level_index(p, level)]; }
    const ZAggregate& z(Pixel p, int level) const { return z_.at(lattice_, p, level); }
    const ZPyramid& z_pyramid() const { return z_; }
    static constexpr uint32_t kGeometryRecordBytes = 64;  // count, z range, Σ1/z, Σn, Σρ, ΣLe, id, emitters
    static constexpr uint32_t kZRecordBytes = 32;         // 1/z range, Σn, nmin, id (and a pad word)
    uint64_t geometry_address(Pixel p) const { return geometry_base_ + address_index(p) * uint64_t{kGeometryRecordBytes}; }
    uint64_t iz_address(Pixel p) const { return iz_base_ + address_index(p) * 4; }
    uint64_t z_address(Pixel p, int level) const {
        return z_base_[static_cast<size_t>(level)] + level_index(p, level) * uint64_t{kZRecordBytes};
    }

    // Emitter edges (docs/design.md "Emitter edges"): per edge pixel the emission sums of its
    // N_e primary samples, in fp32 as the golden model adds them, and the sum over its first
    // own_count(p) (its output's own samples, were it localized). A region of its own after
    // the Z records, one record per padded pixel (only the edge pixels' are touched).
    struct EdgeRecord {
        uint32_t count = 0;
        RgbT<float> sum{};
        RgbT<float> own_sum{};
    };
    static constexpr uint32_t kEdgeRecordBytes = 28;  // count, Σ Le, Σ Le over the own count
    void enable_emitter_edges(uint32_t samples);
    uint32_t emitter_edge_samples() const { return edge_samples_; }
    // Marks the edge pixels (emitter_edge_pixels over the finished G-buffer).
    void set_edge_pixels(const std::vector<Pixel>& pixels);
    bool is_edge(Pixel p) const { return !is_edge_.empty() && is_edge_[padded_index(p)] != 0; }
    EdgeRecord& edge(Pixel p) { return edge_[padded_index(p)]; }
    const EdgeRecord& edge(Pixel p) const { return edge_[padded_index(p)]; }
    // The count n of p's output from its own samples where it is estimated (hab::edge_own_count).
    uint32_t edge_own_count(Pixel p) const {
        const int l = level_of(p);
        return hab::edge_own_count(l, n_[0], localized_count(l));
    }
    uint64_t edge_address(Pixel p) const { return edge_base_ + address_index(p) * uint64_t{kEdgeRecordBytes}; }

    // Quantizes an RGB value to the word format (counting saturations into `saturations`).
    Rgb quantize(const RgbT<float>& v, uint64_t& saturations) const;

    // Address map (bytes): running records, then the level stores, the localized records, the
    // values L̂ (three words and a flag byte each).
    // 4 + 9 w + 8 (+ 3 w demodulated; - 8 without depth words; - 6 w without min and max)
    uint32_t record_bytes() const { return record_bytes_; }
    uint32_t value_bytes() const { return value_bytes_; }    // 3 w + 1
    uint64_t running_address(Pixel p) const { return address_index(p) * uint64_t{record_bytes_}; }
    uint64_t level_address(Pixel p, int level) const {
        return level_base_[static_cast<size_t>(level)] + level_index(p, level) * uint64_t{record_bytes_};
    }
    uint64_t localized_address(Pixel p) const { return localized_base_ + address_index(p) * uint64_t{record_bytes_}; }
    uint64_t value_address(Pixel p) const { return value_base_ + address_index(p) * uint64_t{value_bytes_}; }
    uint64_t footprint_bytes() const { return end_; }
    // The address ranges of level l's own records: its level store (when N_l > 0) and its Z
    // records (criterion 4, l >= 1); in level order also the slice of every per-pixel region
    // that holds the points of Λ_l \ Λ_(l-1). What an on-chip level store may hold.
    std::vector<std::pair<uint64_t, uint64_t>> level_ranges(int level) const;

    const std::vector<Rgb>& values() const { return value_; }
    const std::vector<PointFlag>& flags() const { return flag_; }
    const std::vector<uint8_t>& all_reasons() const { return reasons_; }

    // The pyramid as a per-level dump holds it (docs/formats.md): L̂ (0 where not yet
    // reconstructed), E_l/min/max of the level stores (0 until scattered), samples so far, λ,
    // flags (BASE for points not decided yet).
    PyramidSnapshot snapshot(int64_t pass) const;

private:
    uint32_t edge_samples_ = 0;
    uint64_t edge_base_ = 0;
    std::vector<uint8_t> is_edge_;
    std::vector<EdgeRecord> edge_;
    Lattice lattice_;
    WordFormat format_;
    size_t padded_width_;
    uint32_t record_bytes_;
    uint32_t value_bytes_;
    std::vector<uint32_t> n_;
    std::vector<uint32_t> localized_count_;
    std::vector<PointRecord> running_;
    std::vector<std::vector<PointRecord>> level_;
    std::vector<PointRecord> localized_;
    std::vector<Rgb> value_;
    std::vector<PointFlag> flag_;
    std::vector<uint8_t> reasons_;
    std::vector<Rgb> corrector_;
    bool demodulated_ = false;
    bool z_pyramid_ = false;  // criterion 4: the Z pyramid
    std::vector<Rgb> output_;
    std::vector<PixelGeometryAccumulator> geometry_accumulators_;
    std::vector<PixelGeometry> geometry_;
    ZPyramid z_;
    std::vector<uint64_t> level_base_;
    uint64_t localized_base_ = 0;
    uint64_t value_base_ = 0;
    uint64_t output_base_ = 0;
    uint64_t geometry_base_ = 0;
    uint64_t iz_base_ = 0;
    std::vector<uint64_t> z_base_;
    uint64_t end_ = 0;
    std::vector<uint32_t> address_rank_;  // level order: per padded index, its address index (empty: raster)
};

}  // namespace hab::ctl

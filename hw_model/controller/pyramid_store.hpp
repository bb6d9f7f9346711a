#pragma once
// The contents of the pyramid memory (the functional side of PyramidMemory): per point the
// running record of its samples, the records scattered at each prefix count N_l (one store
// per level, figure 3 of the paper), the record at the localized count max(N_l, N_fail), and
// the reconstruction L̂ with its flag. Also the address map the timing model uses.
#include <array>
#include <cstdint>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/golden_model.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/pyramid_snapshot.hpp"
#include "hw_model/sample_statistics.hpp"
#include "hw_model/controller/word_format.hpp"

namespace hab::ctl {

// One pyramid word group: count, per-channel Σ, min and max (in the word format), and the
// minimum and maximum depth (fp32: the hierarchical Z part).
struct PointRecord {
    uint32_t count = 0;
    Rgb sum{};
    Rgb min{};
    Rgb max{};
    float depth_min = 0.0f;
    float depth_max = 0.0f;

    SampleStatistics<float> statistics() const { return SampleStatistics<float>{count, sum, min, max}; }
};

class PyramidStore {
public:
    PyramidStore(const Lattice& lattice, const WordFormat& format, const std::vector<uint32_t>& n_per_level,
                 uint32_t n_fail);

    const Lattice& lattice() const { return lattice_; }
    const WordFormat& format() const { return format_; }
    const std::vector<uint32_t>& n_per_level() const { return n_; }
    uint32_t localized_count(int level) const { return localized_count_[static_cast<size_t>(level)]; }

    // Adds one sample to p's running record in the word format (quantize after each add).
    // Returns the number of words that saturated.
    uint32_t accumulate(Pixel p, const Rgb& radiance, float depth);

    int level_of(Pixel p) const { return lattice_.level_of(p); }
    size_t level_index(Pixel p, int level) const { return lattice_.level_index(p, level); }
    size_t padded_index(Pixel p) const {
        return static_cast<size_t>(p.y) * padded_width_ + static_cast<size_t>(p.x);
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

    // Quantizes an RGB value to the word format (counting saturations into `saturations`).
    Rgb quantize(const RgbT<float>& v, uint64_t& saturations) const;

    // Address map (bytes): running records, then the level stores, the localized records, the
    // values L̂ (three words and a flag byte each).
    uint32_t record_bytes() const { return record_bytes_; }  // 4 + 9 w + 8
    uint32_t value_bytes() const { return value_bytes_; }    // 3 w + 1
    uint64_t running_address(Pixel p) const { return padded_index(p) * uint64_t{record_bytes_}; }
    uint64_t level_address(Pixel p, int level) const {
        return level_base_[static_cast<size_t>(level)] + level_index(p, level) * uint64_t{record_bytes_};
    }
    uint64_t localized_address(Pixel p) const { return localized_base_ + padded_index(p) * uint64_t{record_bytes_}; }
    uint64_t value_address(Pixel p) const { return value_base_ + padded_index(p) * uint64_t{value_bytes_}; }
    uint64_t footprint_bytes() const { return end_; }

    const std::vector<Rgb>& values() const { return value_; }
    const std::vector<PointFlag>& flags() const { return flag_; }
    const std::vector<uint8_t>& all_reasons() const { return reasons_; }

    // The pyramid as a per-level dump holds it (docs/formats.md): L̂ (0 where not yet
    // reconstructed), E_l/min/max of the level stores (0 until scattered), samples so far, λ,
    // flags (BASE for points not decided yet).
    PyramidSnapshot snapshot(int64_t pass) const;

private:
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
    std::vector<uint64_t> level_base_;
    uint64_t localized_base_ = 0;
    uint64_t value_base_ = 0;
    uint64_t end_ = 0;
};

}  // namespace hab::ctl

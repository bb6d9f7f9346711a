#include "hw_model/controller/pyramid_store.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

PyramidStore::PyramidStore(const Lattice& lattice, const WordFormat& format, const std::vector<uint32_t>& n_per_level,
                           uint32_t n_fail, bool demodulated, bool geometry, RecordLayout layout)
    : lattice_(lattice),
      format_(format),
      padded_width_(static_cast<size_t>(lattice.padded_width())),
      record_bytes_(4 + 3 * format.bytes() + (layout.min_max ? 6 * format.bytes() : 0) + (layout.depth_words ? 8 : 0) +
                    (demodulated ? 3 * format.bytes() : 0) + (layout.zero_count ? 4 : 0)),
      value_bytes_(3 * format.bytes() + 1),
      n_(n_per_level),
      running_(static_cast<size_t>(lattice.padded_pixels())),
      level_(n_per_level.size()),
      localized_(static_cast<size_t>(lattice.padded_pixels())),
      value_(static_cast<size_t>(lattice.padded_pixels())),
      flag_(static_cast<size_t>(lattice.padded_pixels()), PointFlag::base),
      reasons_(static_cast<size_t>(lattice.padded_pixels()), reason_none),
      corrector_(static_cast<size_t>(lattice.padded_pixels())),
      demodulated_(demodulated),
      z_pyramid_(geometry) {
    uint64_t address = static_cast<uint64_t>(lattice.padded_pixels()) * record_bytes();
    for (size_t l = 0; l < n_.size(); ++l) {
        localized_count_.push_back(std::max(n_[l], n_fail));
        level_base_.push_back(address);
        if (n_[l] > 0) {
            const auto points = static_cast<size_t>(lattice.points(static_cast<int>(l)));
            level_[l].resize(points);
            address += points * uint64_t{record_bytes()};
        }
    }
    localized_base_ = address;
    address += static_cast<uint64_t>(lattice.padded_pixels()) * record_bytes();
    value_base_ = address;
    address += static_cast<uint64_t>(lattice.padded_pixels()) * value_bytes();
    const auto pixels = static_cast<size_t>(lattice.padded_pixels());
    if (demodulated) {
        output_.resize(pixels);
        output_base_ = address;
        address += pixels * uint64_t{value_bytes()};
    }
    if (demodulated || geometry) {  // the primary passes' G-buffer: ρ̄ and L̄e for the output, 1/z
        geometry_accumulators_.resize(pixels);
        geometry_.resize(pixels);
        geometry_base_ = address;
        address += pixels * uint64_t{kGeometryRecordBytes};
        iz_base_ = address;
        address += pixels * 4;
    }
    z_base_.assign(n_.size(), address);
    if (geometry) {
        z_.levels.resize(n_.size());
        for (int l = 1; l <= lattice.levels(); ++l) {
            z_.levels[static_cast<size_t>(l)].resize(static_cast<size_t>(lattice.points(l)));
            z_base_[static_cast<size_t>(l)] = address;
            address += static_cast<uint64_t>(lattice.points(l)) * kZRecordBytes;
        }
    }
    end_ = address;
    if (layout.level_order) {  // Λ_0's points, then Λ_1 \ Λ_0's, …: each in raster order
        constexpr uint32_t unranked = UINT32_MAX;
        address_rank_.assign(pixels, unranked);
        uint32_t next = 0;
        for (int l = 0; l <= lattice.levels(); ++l) {
            for (const Pixel& p : lattice.lattice_points(l)) {
                uint32_t& rank = address_rank_[padded_index(p)];
                if (rank == unranked) rank = next++;
            }
        }
    }
}

std::vector<std::pair<uint64_t, uint64_t>> PyramidStore::level_ranges(int level) const {
    std::vector<std::pair<uint64_t, uint64_t>> ranges;
    const auto l = static_cast<size_t>(level);
    const auto points = static_cast<uint64_t>(lattice_.points(level));
    if (has_level_store(level)) ranges.emplace_back(level_base_[l], level_base_[l] + points * record_bytes_);
    if (z_pyramid_ && level >= 1) ranges.emplace_back(z_base_[l], z_base_[l] + points * kZRecordBytes);
    if (!address_rank_.empty()) {
        // The slice [P_(l-1), P_l) of each per-pixel region: the points of Λ_l \ Λ_(l-1).
        const uint64_t first = level == 0 ? 0 : static_cast<uint64_t>(lattice_.points(level - 1));
        const auto slice = [&](uint64_t base, uint64_t bytes) {
            ranges.emplace_back(base + first * bytes, base + points * bytes);
        };
        slice(0, record_bytes_);
        slice(localized_base_, record_bytes_);
        slice(value_base_, value_bytes_);
        if (demodulated_) slice(output_base_, value_bytes_);
        if (!geometry_.empty()) {
            slice(geometry_base_, kGeometryRecordBytes);
            slice(iz_base_, 4);
        }
    }
    return ranges;
}

void PyramidStore::enable_emitter_edges(uint32_t samples) {
    if (samples == 0) return;
    if (!demodulated_) throw std::logic_error("pyramid store: emitter-edge samples need the demodulated output");
    edge_samples_ = samples;
    edge_base_ = end_;
    const auto pixels = static_cast<size_t>(lattice_.padded_pixels());
    edge_.assign(pixels, EdgeRecord{});
    is_edge_.assign(pixels, 0);
    end_ += pixels * uint64_t{kEdgeRecordBytes};
}

void PyramidStore::set_edge_pixels(const std::vector<Pixel>& pixels) {
    std::fill(is_edge_.begin(), is_edge_.end(), 0);
    for (const Pixel& p : pixels) is_edge_[padded_index(p)] = 1;
}

uint32_t PyramidStore::accumulate(Pixel p, const Rgb& value, float depth, const Rgb& radiance) {
    PointRecord& r = running(p);
    const bool first = r.count == 0;
    uint32_t saturated = 0;
    // (Zero before it enters the word format, as the golden model counts it.)
    if (value[0] == 0.0f && value[1] == 0.0f && value[2] == 0.0f) ++r.zeros;
    // The sample enters in the word format; the sum is rounded to it after the add (for fp32
    // the double add rounded to float equals the float add: 53 >= 2*24 + 2).
    const auto add = [&](float& sum, float sample) {
        bool sample_saturated = false, sum_saturated = false;
        const float v = format_.quantize(static_cast<double>(sample), sample_saturated);
        sum = format_.quantize(static_cast<double>(sum) + static_cast<double>(v), sum_saturated);
        saturated += static_cast<uint32_t>(sample_saturated) + static_cast<uint32_t>(sum_saturated);
        return v;
    };
    for (int c = 0; c < kChannels; ++c) {
        const float v = add(r.sum[c], value[c]);
        r.min[c] = first ? v : std::min(r.min[c], v);
        r.max[c] = first ? v : std::max(r.max[c], v);
        if (demodulated_) add(r.radiance_sum[c], radiance[c]);
    }
    r.depth_min = first ? depth : std::min(r.depth_min, depth);
    r.depth_max = first ? depth : std::max(r.depth_max, depth);
    ++r.count;
    return saturated;
}

Rgb PyramidStore::quantize(const RgbT<float>& v, uint64_t& saturations) const {
    Rgb out;
    for (int c = 0; c < kChannels; ++c) {
        bool saturated = false;
        out[c] = format_.quantize(static_cast<double>(v[c]), saturated);
        saturations += saturated ? 1 : 0;
    }
    return out;
}

PyramidSnapshot PyramidStore::snapshot(int64_t pass) const {
    PyramidSnapshot out;
    out.padded_width = lattice_.padded_width();
    out.padded_height = lattice_.padded_height();
    out.pass = pass;
    for (int l = 0; l <= lattice_.levels(); ++l) {
        LevelSnapshot level;
        level.level = l;
        level.stride = lattice_.stride(l);
        level.width = lattice_.level_width(l);
        level.height = lattice_.level_height(l);
        level.n = n_[static_cast<size_t>(l)];
        const std::vector<Pixel> points = lattice_.lattice_points(l);
        reserve_optional_groups(level, points.size(), demodulated_, z_pyramid_);
        for (size_t k = 0; k < points.size(); ++k) {
            const Pixel p = points[k];
            if (demodulated_) level.reflected[k] = value(p);
            if (z_pyramid_) {
                level.reasons[k] = reasons_[lattice_.padded_index(p)];
                if (l >= 1 && lattice_.level_of(p) == l) set_z_entry(level, k, z(p, l));
            }
            const bool scattered = has_level_store(l) && at_level(p, l).count == level.n;
            const SampleStatistics<float> e = scattered ? at_level(p, l).statistics() : SampleStatistics<float>{};
            level.reconstructed.push_back(output(p));
            level.estimate.push_back(scattered ? e.mean() : Rgb{});
            level.min.push_back(e.min);
            level.max.push_back(e.max);
            level.samples.push_back(running(p).count);
            level.corrector.push_back(lattice_.level_of(p) == l ? corrector(p) : Rgb{});
            level.flags.push_back(flag(p));
        }
        out.levels.push_back(std::move(level));
    }
    return out;
}

}  // namespace hab::ctl

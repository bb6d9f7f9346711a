#include "hw_model/controller/pyramid_store.hpp"

#include <algorithm>

namespace hab::ctl {

PyramidStore::PyramidStore(const Lattice& lattice, const WordFormat& format, const std::vector<uint32_t>& n_per_level,
                           uint32_t n_fail)
    : lattice_(lattice),
      format_(format),
      padded_width_(static_cast<size_t>(lattice.padded_width())),
      record_bytes_(4 + 9 * format.bytes() + 8),
      value_bytes_(3 * format.bytes() + 1),
      n_(n_per_level),
      running_(static_cast<size_t>(lattice.padded_pixels())),
      level_(n_per_level.size()),
      localized_(static_cast<size_t>(lattice.padded_pixels())),
      value_(static_cast<size_t>(lattice.padded_pixels())),
      flag_(static_cast<size_t>(lattice.padded_pixels()), PointFlag::base),
      reasons_(static_cast<size_t>(lattice.padded_pixels()), reason_none),
      corrector_(static_cast<size_t>(lattice.padded_pixels())) {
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
    end_ = address;
}

uint32_t PyramidStore::accumulate(Pixel p, const Rgb& radiance, float depth) {
    PointRecord& r = running(p);
    const bool first = r.count == 0;
    uint32_t saturated = 0;
    for (int c = 0; c < kChannels; ++c) {
        // The sample enters in the word format; the sum is rounded to it after the add (for
        // fp32 the double add rounded to float equals the float add: 53 >= 2*24 + 2).
        bool sample_saturated = false, sum_saturated = false;
        const float v = format_.quantize(static_cast<double>(radiance[c]), sample_saturated);
        r.sum[c] = format_.quantize(static_cast<double>(r.sum[c]) + static_cast<double>(v), sum_saturated);
        r.min[c] = first ? v : std::min(r.min[c], v);
        r.max[c] = first ? v : std::max(r.max[c], v);
        saturated += static_cast<uint32_t>(sample_saturated) + static_cast<uint32_t>(sum_saturated);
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
        for (const Pixel& p : lattice_.lattice_points(l)) {
            const bool scattered = has_level_store(l) && at_level(p, l).count == level.n;
            const SampleStatistics<float> e = scattered ? at_level(p, l).statistics() : SampleStatistics<float>{};
            level.reconstructed.push_back(value(p));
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

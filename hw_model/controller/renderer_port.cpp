#include "hw_model/controller/renderer_port.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

void declare_parameters(Parameters<RendererPortConfig>& p) {
    p.whole("fragments_per_cycle", &RendererPortConfig::fragments_per_cycle, 1, 1024, "rasterizer output rate");
    p.whole("submission_setup_cycles", &RendererPortConfig::submission_setup_cycles, 0, kMaxCount,
            "per geometry submission (one sample index of a pass)");
    p.choice("order", &RendererPortConfig::order, {"sample", "tile"},
             "fragment order: a pass's samples one after the other over every point, or tile by tile in groups "
             "of `tile_samples` (see [Tile order](#tile-order))")
        .written_unless_default(&RendererPortConfig::order);
    p.whole("tile_points", &RendererPortConfig::tile_points, 1, 4096, "tile order: a tile's side in points of the pass's target")
        .written_unless_default(&RendererPortConfig::tile_points);
    p.whole("tile_samples", &RendererPortConfig::tile_samples, 1, 4096,
            "tile order: samples of a group, streamed tile by tile")
        .written_unless_default(&RendererPortConfig::tile_samples);
}

namespace {
constexpr size_t kMaxChunkEntries = size_t{1} << 20;
}

RendererPort::RendererPort(std::string name, const RendererPortConfig& config, Renderer& renderer, const Lattice& lattice,
                           Link<PassRequest>& requests, Link<Fragment>& fragments,
                           Link<PrimaryFragment>* primary_fragments, bool reflected, StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      renderer_(renderer),
      lattice_(lattice),
      requests_(requests),
      fragments_(fragments),
      primary_fragments_(primary_fragments),
      reflected_(reflected),
      passes_(stats.counter("passes")),
      estimation_passes_(stats.counter("estimation_passes")),
      failsafe_passes_(stats.counter("failsafe_passes")),
      primary_passes_(stats.counter("primary_passes")),
      submissions_(stats.counter("geometry_submissions")),
      fragments_sent_(stats.counter("fragments")),
      setup_cycles_(stats.counter("setup_cycles")),
      stall_cycles_(stats.counter("output_stall_cycles")) {
    tiled_ = config_.order == "tile";
    if (tiled_) tiles_ = &stats.counter("tiles");
    consumes(requests_);
    produces(fragments_);
    if (primary_fragments_ != nullptr) produces(*primary_fragments_);
}

bool RendererPort::full() const {
    return pass_ && pass_->kind == PassKind::primary ? primary_fragments_->full() : fragments_.full();
}

bool RendererPort::can_push() const {
    return pass_ && pass_->kind == PassKind::primary ? primary_fragments_->can_push() : fragments_.can_push();
}

void RendererPort::load_chunk(uint32_t begin) {
    const size_t pixels = pass_->pixels.whole_level ? static_cast<size_t>(lattice_.points(pass_->pixels.level))
                                                    : pass_->pixels.pixels.size();
    auto per_chunk = static_cast<uint32_t>(std::max<size_t>(1, kMaxChunkEntries / std::max<size_t>(pixels, 1)));
    // Tile order: whole groups of samples a chunk (a group's tiles need all its samples).
    if (tiled_) per_chunk = std::max(config_.tile_samples, per_chunk / config_.tile_samples * config_.tile_samples);
    chunk_end_ = begin + std::min(per_chunk, pass_->end_sample - begin);
    if (pass_->kind == PassKind::primary) {
        if (primary_fragments_ == nullptr) throw std::logic_error("renderer port: a primary pass with no G-buffer to feed");
        renderer_.primary(lattice_, ShadeRequest{begin, chunk_end_, pass_->pixels, SampleStream::shared, false},
                          primary_chunk_);
    } else {
        renderer_.shade(lattice_, ShadeRequest{begin, chunk_end_, pass_->pixels, SampleStream::shared, reflected_}, chunk_);
    }
    if (tiled_) {
        sort_into_tiles(pass_->kind == PassKind::primary ? primary_chunk_.pixels : chunk_.pixels,
                        pass_->pixels.whole_level ? lattice_.stride(pass_->pixels.level) : 1);
    }
}

void RendererPort::sort_into_tiles(const std::vector<Pixel>& pixels, int stride) {
    const uint64_t side = static_cast<uint64_t>(stride) * config_.tile_points;  // in pixels
    tile_keys_.clear();
    for (size_t k = 0; k < pixels.size(); ++k) {
        const auto tx = static_cast<uint64_t>(pixels[k].x) / side, ty = static_cast<uint64_t>(pixels[k].y) / side;
        tile_keys_.emplace_back((ty << 32) | tx, k);
    }
    std::stable_sort(tile_keys_.begin(), tile_keys_.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    tile_pixels_.clear();
    tile_start_.clear();
    for (size_t i = 0; i < tile_keys_.size(); ++i) {
        if (i == 0 || tile_keys_[i].first != tile_keys_[i - 1].first) tile_start_.push_back(i);
        tile_pixels_.push_back(tile_keys_[i].second);
    }
    tile_start_.push_back(tile_keys_.size());
}

void RendererPort::start_group(uint32_t begin) {
    group_begin_ = begin;
    group_end_ = begin + std::min(config_.tile_samples, pass_->end_sample - begin);
    sample_ = begin;
    tile_ = 0;
    pixel_ = 0;
    const uint32_t submissions = group_end_ - group_begin_;
    setup_left_ = submissions * config_.submission_setup_cycles;  // the group's geometry binned first
    submissions_ += submissions;
}

void RendererPort::tick(uint64_t) {
    if (!pass_) {
        if (!requests_.can_pop()) {
            set_state(UnitState::idle);
            return;
        }
        pass_ = requests_.pop();
        ++passes_;
        ++(pass_->kind == PassKind::estimation ? estimation_passes_
           : pass_->kind == PassKind::failsafe ? failsafe_passes_
                                               : primary_passes_);
        sample_ = pass_->first_sample;
        pixel_ = 0;
        chunk_end_ = sample_;
        if (tiled_) {
            start_group(sample_);
        } else {
            setup_left_ = config_.submission_setup_cycles;
            ++submissions_;
        }
    }
    if (next_unloaded() >= chunk_end_) load_chunk(next_unloaded());
    if (setup_left_ > 0) {
        --setup_left_;
        ++setup_cycles_;
        note_progress();
        set_state(UnitState::busy);
        return;
    }
    uint32_t sent = 0;
    const bool primary = pass_->kind == PassKind::primary;
    const size_t pixels = primary ? primary_chunk_.pixels.size() : chunk_.pixels.size();
    const auto emit = [&](size_t k, bool last) {
        if (primary) {
            const size_t e = primary_chunk_.index(k, sample_);
            primary_fragments_->push(PrimaryFragment{primary_chunk_.pixels[k], sample_, primary_chunk_.hits[e], pass_->id, last});
        } else {
            const size_t e = chunk_.index(k, sample_);
            fragments_.push(Fragment{chunk_.pixels[k], sample_, chunk_.radiance[e], chunk_.depth[e], pass_->id, last,
                                     reflected_ ? chunk_.reflected[e] : Rgb{}});
        }
        ++fragments_sent_;
        ++sent;
    };
    if (tiled_) {
        // Tile by tile; within a tile sample by sample, its points in raster order.
        while (sent < config_.fragments_per_cycle && can_push()) {
            const size_t in_tile = tile_start_[tile_ + 1] - tile_start_[tile_];
            const bool last_point = pixel_ + 1 == in_tile;
            const bool last_sample = sample_ + 1 == group_end_;
            const bool last_tile = tile_ + 2 == tile_start_.size();
            const bool last = last_point && last_sample && last_tile && group_end_ == pass_->end_sample;
            if (pixel_ == 0 && sample_ == group_begin_) ++*tiles_;
            emit(tile_pixels_[tile_start_[tile_] + pixel_], last);
            if (last) {
                pass_.reset();
                break;
            }
            if (!last_point) {
                ++pixel_;
                continue;
            }
            pixel_ = 0;
            if (!last_sample) {
                ++sample_;
                continue;
            }
            sample_ = group_begin_;
            if (!last_tile) {
                ++tile_;
                continue;
            }
            start_group(group_end_);  // the next group begins with its setup
            break;
        }
        if (sent == 0) ++stall_cycles_;
        set_state(sent > 0 ? UnitState::busy : UnitState::stalled);
        return;
    }
    while (sent < config_.fragments_per_cycle && can_push()) {
        const size_t k = pixel_;
        const bool last_pixel = k + 1 == pixels;
        const bool last = last_pixel && sample_ + 1 == pass_->end_sample;
        emit(k, last);
        if (last) {
            pass_.reset();
            break;
        }
        if (last_pixel) {
            ++sample_;
            pixel_ = 0;
            setup_left_ = config_.submission_setup_cycles;
            ++submissions_;
            break;  // the next submission begins with its setup
        }
        ++pixel_;
    }
    if (sent == 0) ++stall_cycles_;
    set_state(sent > 0 ? UnitState::busy : UnitState::stalled);
}

Unit::Quiet RendererPort::quiet(uint64_t from) {
    if (!pass_) return Quiet{requests_.can_pop() ? from : UINT64_MAX, UnitState::idle, false};
    if (next_unloaded() >= chunk_end_) return Quiet{from, state(), false};  // a chunk to shade
    if (setup_left_ > 0) return Quiet{from + setup_left_, UnitState::busy, true};
    return Quiet{full() ? UINT64_MAX : from, UnitState::stalled, false};
}

void RendererPort::skip(uint64_t n) {
    if (!pass_) return;
    if (setup_left_ > 0) {  // n <= setup_left_
        setup_left_ -= static_cast<uint32_t>(n);
        setup_cycles_ += n;
        note_progress(n);
        return;
    }
    stall_cycles_ += n;  // the fragment link is full
}

std::string RendererPort::waiting_on() const {
    if (!pass_) return "a pass request";
    if (setup_left_ > 0) return "submission setup (" + std::to_string(setup_left_) + " cycles left)";
    return "room in link '" + fragments_.name() + "' (pass " + std::to_string(pass_->id) + ", sample " +
           std::to_string(sample_) + ")";
}

}  // namespace hab::ctl

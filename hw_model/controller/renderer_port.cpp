#include "hw_model/controller/renderer_port.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

void declare_parameters(Parameters<RendererPortConfig>& p) {
    p.whole("fragments_per_cycle", &RendererPortConfig::fragments_per_cycle, 1, 1024, "rasterizer output rate");
    p.whole("submission_setup_cycles", &RendererPortConfig::submission_setup_cycles, 0, kMaxCount,
            "per geometry submission (one sample index of a pass)");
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

void RendererPort::load_chunk() {
    const size_t pixels = pass_->pixels.whole_level ? static_cast<size_t>(lattice_.points(pass_->pixels.level))
                                                    : pass_->pixels.pixels.size();
    const auto per_chunk = static_cast<uint32_t>(std::max<size_t>(1, kMaxChunkEntries / std::max<size_t>(pixels, 1)));
    const uint32_t begin = sample_;
    chunk_end_ = begin + std::min(per_chunk, pass_->end_sample - begin);
    if (pass_->kind == PassKind::primary) {
        if (primary_fragments_ == nullptr) throw std::logic_error("renderer port: a primary pass with no G-buffer to feed");
        renderer_.primary(lattice_, ShadeRequest{begin, chunk_end_, pass_->pixels, SampleStream::shared, false},
                          primary_chunk_);
    } else {
        renderer_.shade(lattice_, ShadeRequest{begin, chunk_end_, pass_->pixels, SampleStream::shared, reflected_}, chunk_);
    }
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
        setup_left_ = config_.submission_setup_cycles;
        ++submissions_;
    }
    if (sample_ >= chunk_end_) load_chunk();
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
    while (sent < config_.fragments_per_cycle && can_push()) {
        const size_t k = pixel_;
        const bool last_pixel = k + 1 == pixels;
        const bool last = last_pixel && sample_ + 1 == pass_->end_sample;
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
    if (sample_ >= chunk_end_) return Quiet{from, state(), false};  // a chunk to shade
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

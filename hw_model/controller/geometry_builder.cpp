#include "hw_model/controller/geometry_builder.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

void declare_parameters(Parameters<GeometryConfig>& p) {
    p.whole("max_outstanding", &GeometryConfig::max_outstanding, 1, 65536, "G-buffer read-modify-writes, or Z points, in flight");
    p.whole("compute_latency_cycles", &GeometryConfig::compute_latency_cycles, 0, kMaxCount,
            "one aggregate (a pixel's finish, a Z record)");
}

namespace {
constexpr size_t kQueueLimit = 16;  // requests waiting for the request link
}

GeometryBuilder::GeometryBuilder(std::string name, const GeometryConfig& config, PyramidStore& store, uint32_t primary_spp,
                                 Link<PrimaryFragment>& fragments, Link<MemRequest>& memory_requests,
                                 Link<MemResponse>& memory_responses, Link<PassDone>& done, StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      store_(store),
      lattice_(store.lattice()),
      primary_spp_(primary_spp),
      fragments_(fragments),
      requests_(memory_requests),
      responses_(memory_responses),
      done_(done),
      slots_(config.max_outstanding),
      jobs_(config.max_outstanding),
      fragments_in_(stats.counter("primary_fragments")),
      pixel_records_(stats.counter("pixel_records")),
      z_records_(stats.counter("z_records")),
      hazard_stall_cycles_(stats.counter("hazard_stall_cycles")),
      memory_stall_cycles_(stats.counter("memory_stall_cycles")),
      accumulate_cycles_(stats.counter("accumulate_cycles")),
      build_cycles_(stats.counter("build_cycles")) {
    if (!store.demodulated() && !store.has_z_pyramid()) {
        throw std::logic_error("geometry builder: the pyramid store holds no G-buffer");
    }
    for (uint32_t i = config.max_outstanding; i-- > 0;) {
        free_.push_back(i);
        free_jobs_.push_back(i);
    }
    if (store.has_z_pyramid() || store.demodulated()) locked_.assign(static_cast<size_t>(lattice_.padded_pixels()), 0);
    consumes(fragments_);
    produces(requests_);
    consumes(responses_);
    produces(done_);
}

void GeometryBuilder::write(uint64_t address, uint32_t bytes) {
    queue_.push_back(MemRequest{MemOp::write, address, bytes, kWriteTag});
    ++writes_in_flight_;
}

void GeometryBuilder::on_fragment_read(uint32_t tag) {
    Slot& slot = slots_[tag];
    const PrimaryFragment& f = slot.fragment;
    if (is_edge_fragment(f)) {  // Σ Le in sample order, fp32 as edge_emission adds it
        PyramidStore::EdgeRecord& e = store_.edge(f.pixel);
        if (e.count != f.sample) throw std::logic_error("geometry builder: edge samples of a pixel must arrive in order");
        for (int c = 0; c < kChannels; ++c) e.sum[c] += f.hit.emission[c];
        ++e.count;
        if (e.count == store_.edge_own_count(f.pixel)) e.own_sum = e.sum;
        slot.pending_writes = 1;
        queue_.push_back(MemRequest{MemOp::write, store_.edge_address(f.pixel), PyramidStore::kEdgeRecordBytes, tag});
        return;
    }
    PixelGeometryAccumulator& acc = store_.geometry_accumulator(f.pixel);
    if (acc.count != f.sample) throw std::logic_error("geometry builder: primary samples of a pixel must arrive in order");
    acc.add(f.hit);
    slot.pending_writes = 1;
    queue_.push_back(MemRequest{MemOp::write, store_.geometry_address(f.pixel), PyramidStore::kGeometryRecordBytes, tag});
    if (acc.count == primary_spp_) {  // the pixel's aggregates, and its 1/z for the refiner
        store_.geometry(f.pixel) = acc.finish();
        ++pixel_records_;
        queue_.push_back(MemRequest{MemOp::write, store_.iz_address(f.pixel), 4, tag});
        ++slot.pending_writes;
    }
}

void GeometryBuilder::on_fragment_write(uint32_t tag) {
    Slot& slot = slots_[tag];
    if (--slot.pending_writes > 0) return;
    locked_[store_.padded_index(slot.fragment.pixel)] = 0;
    ++retired_;
    free_.push_back(tag);
}

void GeometryBuilder::accumulate_tick() {
    ++accumulate_cycles_;
    bool hazard = false;
    while (queue_.size() < kQueueLimit && fragments_.can_pop() && !free_.empty()) {
        const PrimaryFragment& f = fragments_.front();
        const size_t index = store_.padded_index(f.pixel);
        if (locked_[index]) {
            hazard = true;
            break;
        }
        const uint32_t tag = free_.back();
        free_.pop_back();
        slots_[tag] = Slot{fragments_.pop(), 0};
        const PrimaryFragment& g = slots_[tag].fragment;
        locked_[index] = 1;
        pass_id_ = g.pass_id;
        last_seen_ = last_seen_ || g.last_of_pass;
        ++received_;
        ++fragments_in_;
        if (is_edge_fragment(g)) {
            queue_.push_back(MemRequest{MemOp::read, store_.edge_address(g.pixel), PyramidStore::kEdgeRecordBytes, tag});
        } else {
            queue_.push_back(MemRequest{MemOp::read, store_.geometry_address(g.pixel), PyramidStore::kGeometryRecordBytes, tag});
        }
    }
    if (hazard) ++hazard_stall_cycles_;
    if (last_seen_ && retired_ == received_ && queue_.empty()) {
        last_seen_ = false;
        received_ = retired_ = 0;
        // The stream builds Z_m, and its line buffer holds what the edge pixels are read off
        // (each pixel's emitter count and its eight neighbours'): with emitter edges it runs
        // without the Z pyramid too, reading every record once.
        const bool z_pyramid = store_.has_z_pyramid() && lattice_.levels() >= 1;
        if ((z_pyramid || edge_pass_id_ != UINT32_MAX) && pass_id_ != edge_pass_id_) {
            phase_ = Phase::stream_finest;
            points_ = z_pyramid ? lattice_.new_points(lattice_.levels()) : std::vector<Pixel>{};
            row_reads_left_.assign(static_cast<size_t>(lattice_.padded_height()),
                                   static_cast<uint32_t>(lattice_.padded_width()));
            rows_complete_ = 0;
            next_read_ = 0;
            next_point_ = 0;
        } else {
            phase_ = Phase::report;
        }
    }
}

void GeometryBuilder::stream_tick(uint64_t cycle) {
    ++build_cycles_;
    const int m = lattice_.levels();
    const auto width = static_cast<size_t>(lattice_.padded_width());
    const auto height = static_cast<uint32_t>(lattice_.padded_height());
    while (rows_complete_ < height && row_reads_left_[rows_complete_] == 0) ++rows_complete_;
    // Read the G-buffer once, in raster order, into the line buffer.
    const size_t pixels = static_cast<size_t>(lattice_.padded_pixels());
    while (next_read_ < pixels && stream_reads_in_flight_ < config_.max_outstanding && queue_.size() < kQueueLimit) {
        const Pixel p{static_cast<int32_t>(next_read_ % width), static_cast<int32_t>(next_read_ / width)};
        queue_.push_back(MemRequest{MemOp::read, store_.geometry_address(p), PyramidStore::kGeometryRecordBytes,
                                    kStreamTagBase + static_cast<uint32_t>(p.y)});
        ++stream_reads_in_flight_;
        ++next_read_;
    }
    // One point a cycle once the rows of its support are in.
    if (next_point_ < points_.size()) {
        const Pixel p = points_[next_point_];
        const uint32_t last_row = std::min<uint32_t>(static_cast<uint32_t>(p.y) + 1, height - 1);
        if (rows_complete_ > last_row) {
            store_.z(p, m) = z_aggregate(lattice_, store_.all_geometry(), store_.z_pyramid(), p, m);
            computing_.emplace_back(cycle + config_.compute_latency_cycles, p);
            ++next_point_;
        }
    }
    while (!computing_.empty() && computing_.front().first <= cycle) {
        write(store_.z_address(computing_.front().second, m), PyramidStore::kZRecordBytes);
        ++z_records_;
        computing_.pop_front();
    }
    if (next_point_ == points_.size() && computing_.empty() && queue_.empty() && writes_in_flight_ == 0 &&
        stream_reads_in_flight_ == 0) {
        if (store_.has_z_pyramid() && m - 1 >= 1) {
            start_combine_level(m - 1);
        } else {
            phase_ = Phase::report;
        }
    }
}

void GeometryBuilder::start_combine_level(int level) {
    phase_ = Phase::combine;
    level_ = level;
    points_ = lattice_.new_points(level);
    next_point_ = 0;
    jobs_done_ = 0;
}

void GeometryBuilder::combine_tick(uint64_t cycle) {
    ++build_cycles_;
    // Due jobs compute their aggregate from the children now in the store, and write it.
    for (uint32_t tag = 0; tag < jobs_.size(); ++tag) {
        Job& job = jobs_[tag];
        if (!job.computing || job.ready > cycle) continue;
        store_.z(job.pixel, level_) = z_aggregate(lattice_, store_.all_geometry(), store_.z_pyramid(), job.pixel, level_);
        write(store_.z_address(job.pixel, level_), PyramidStore::kZRecordBytes);
        ++z_records_;
        job = Job{};
        free_jobs_.push_back(tag);
        ++jobs_done_;
    }
    while (next_point_ < points_.size() && !free_jobs_.empty() && queue_.size() < kQueueLimit) {
        const uint32_t tag = free_jobs_.back();
        free_jobs_.pop_back();
        Job& job = jobs_[tag];
        job = Job{points_[next_point_++], 0, false, 0};
        Pixel children[4];
        const int count = z_children(lattice_, job.pixel, level_, children);
        for (int k = 0; k < count; ++k) {
            queue_.push_back(MemRequest{MemOp::read, store_.z_address(children[k], level_ + 1), PyramidStore::kZRecordBytes, tag});
            ++job.pending;
        }
    }
    if (jobs_done_ == points_.size() && queue_.empty() && writes_in_flight_ == 0) {
        if (level_ - 1 >= 1) {
            start_combine_level(level_ - 1);
        } else {
            phase_ = Phase::report;
        }
    }
}

void GeometryBuilder::tick(uint64_t cycle) {
    bool worked = false;
    while (responses_.can_pop()) {
        const MemResponse r = responses_.pop();
        worked = true;
        if (r.tag == kWriteTag) {
            --writes_in_flight_;
        } else if (r.tag >= kStreamTagBase) {
            --row_reads_left_[r.tag - kStreamTagBase];
            --stream_reads_in_flight_;
        } else if (phase_ == Phase::accumulate) {
            if (r.op == MemOp::read) {
                on_fragment_read(r.tag);
            } else {
                on_fragment_write(r.tag);
            }
        } else {  // a child's record for a combine job
            Job& job = jobs_[r.tag];
            if (--job.pending == 0) {
                job.computing = true;
                job.ready = cycle + config_.compute_latency_cycles;
            }
        }
    }
    const bool active = phase_ != Phase::accumulate || free_.size() < slots_.size() || fragments_.can_pop() || last_seen_;
    switch (phase_) {
        case Phase::accumulate:
            if (active) accumulate_tick();
            break;
        case Phase::stream_finest: stream_tick(cycle); break;
        case Phase::combine: combine_tick(cycle); break;
        case Phase::report:
            if (done_.can_push()) {
                done_.push(PassDone{pass_id_});
                phase_ = Phase::accumulate;
                worked = true;
            }
            break;
    }
    bool stalled = false;
    while (!queue_.empty()) {
        if (!requests_.can_push()) {
            ++memory_stall_cycles_;
            stalled = true;
            break;
        }
        requests_.push(queue_.front());
        queue_.pop_front();
        worked = true;
    }
    if (worked) note_progress();
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : active ? UnitState::busy : UnitState::idle);
}

std::string GeometryBuilder::waiting_on() const {
    switch (phase_) {
        case Phase::accumulate:
            return std::to_string(slots_.size() - free_.size()) + " G-buffer read-modify-write(s) in flight; primary fragments on '" +
                   fragments_.name() + "'";
        case Phase::stream_finest:
            return "streaming the G-buffer: " + std::to_string(rows_complete_) + " rows in, " + std::to_string(next_point_) +
                   " of " + std::to_string(points_.size()) + " Z records of level " + std::to_string(lattice_.levels());
        case Phase::combine:
            return "level " + std::to_string(level_) + " of the Z pyramid: " + std::to_string(jobs_done_) + " of " +
                   std::to_string(points_.size()) + " records";
        case Phase::report: return "room in link '" + done_.name() + "'";
    }
    return "?";
}

}  // namespace hab::ctl

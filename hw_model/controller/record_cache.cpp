#include "hw_model/controller/record_cache.hpp"

#include <algorithm>
#include <stdexcept>

#include "hw_model/controller/memory_energy.hpp"

namespace hab::ctl {

namespace {
// A client's fills, write-backs and write-arounds waiting for its memory link: a request is
// not taken while this many are queued (the lookup stage's output buffer).
constexpr size_t kDownQueueLimit = 16;
}  // namespace

void declare_parameters(Parameters<CacheConfig>& p) {
    p.whole("bytes", &CacheConfig::bytes, 0, uint64_t{1} << 40,
            "record cache size; 0: none (see [Record cache](#record-cache))");
    p.whole("line_bytes", &CacheConfig::line_bytes, 1, 4096, "a line: the unit of allocation, fill and write-back");
    p.whole("ways", &CacheConfig::ways, 1, 1024, "lines per set (LRU within a set)");
    p.whole("ports", &CacheConfig::ports, 1, 64, "lookups started per cycle");
    p.whole("hit_latency_cycles", &CacheConfig::hit_latency_cycles, 1, kMaxCount, "lookup -> response pushed");
    p.whole("mshrs", &CacheConfig::mshrs, 1, 65536, "lines being filled at once");
    p.whole("writeback_buffer", &CacheConfig::writeback_buffer, 1, 65536,
            "dirty victims held before they drain to the memory all at once (after the fills)");
    p.number("read_pj_per_bit", &CacheConfig::read_pj_per_bit, 0, 1e6,
             "energy per bit read from its array; 0: Horowitz's figure for `bytes`")
        .written_as([](const CacheConfig& c) { return cache_energy_figures(c).read_pj_per_bit; });
    p.number("write_pj_per_bit", &CacheConfig::write_pj_per_bit, 0, 1e6,
             "energy per bit written to its array; 0: Horowitz's figure for `bytes`")
        .written_as([](const CacheConfig& c) { return cache_energy_figures(c).write_pj_per_bit; });
}

void check_cache_config(const CacheConfig& c) {
    if (c.bytes == 0) return;
    const uint64_t set_bytes = uint64_t{c.line_bytes} * c.ways;
    if (c.bytes % set_bytes != 0) {
        throw std::invalid_argument("bytes " + std::to_string(c.bytes) + " is not a whole number of sets of " +
                                    std::to_string(c.ways) + " lines of " + std::to_string(c.line_bytes) + " bytes (" +
                                    std::to_string(set_bytes) + " bytes a set)");
    }
}

RecordCache::RecordCache(std::string name, const CacheConfig& config, std::vector<Client> clients, StatsScope stats)
    : Unit(std::move(name)),
      config_(config),
      clients_(std::move(clients)),
      read_hits_(stats.counter("read_hits")),
      read_misses_(stats.counter("read_misses")),
      write_hits_(stats.counter("write_hits")),
      write_arounds_(stats.counter("write_arounds")),
      merged_misses_(stats.counter("merged_misses")),
      fills_(stats.counter("fills")),
      writebacks_(stats.counter("writebacks")),
      flush_writebacks_(stats.counter("flush_writebacks")),
      read_bytes_(stats.counter("read_bytes")),
      write_bytes_(stats.counter("write_bytes")),
      fill_bytes_(stats.counter("fill_bytes")),
      writeback_bytes_(stats.counter("writeback_bytes")),
      resource_stall_cycles_(stats.counter("resource_stall_cycles")),
      mshr_stall_cycles_(stats.counter("mshr_stall_cycles")),
      set_stall_cycles_(stats.counter("set_stall_cycles")),
      queue_stall_cycles_(stats.counter("queue_stall_cycles")),
      writeback_stall_cycles_(stats.counter("writeback_stall_cycles")),
      response_stall_cycles_(stats.counter("response_stall_cycles")) {
    check_cache_config(config_);
    if (config_.bytes == 0) throw std::invalid_argument("record cache: bytes must be > 0");
    sets_ = config_.bytes / (uint64_t{config_.line_bytes} * config_.ways);
    lines_.resize(sets_ * config_.ways);
    fill_waiters_.resize(lines_.size());
    down_queue_.resize(clients_.size());
    for (const Client& c : clients_) {
        consumes(*c.requests);
        produces(*c.responses);
        produces(*c.to_memory);
        consumes(*c.from_memory);
        client_read_hits_.push_back(&stats.counter(c.name + ".read_hits"));
        client_read_misses_.push_back(&stats.counter(c.name + ".read_misses"));
        client_read_bytes_.push_back(&stats.counter(c.name + ".read_bytes"));
        client_write_bytes_.push_back(&stats.counter(c.name + ".write_bytes"));
    }
}

void RecordCache::array_read(uint32_t client, uint64_t bytes) {
    read_bytes_ += bytes;
    *client_read_bytes_[client] += bytes;
}

void RecordCache::array_write(uint32_t client, uint64_t bytes) {
    write_bytes_ += bytes;
    *client_write_bytes_[client] += bytes;
}

int RecordCache::find(uint64_t line) const {
    const size_t base = static_cast<size_t>(line % sets_) * config_.ways;
    for (size_t w = 0; w < config_.ways; ++w) {
        const Line& l = lines_[base + w];
        if (l.valid && l.line == line) return static_cast<int>(base + w);
    }
    return -1;
}

uint32_t RecordCache::victim(uint64_t set) const {
    const size_t base = static_cast<size_t>(set) * config_.ways;
    uint32_t best = UINT32_MAX;
    for (size_t w = 0; w < config_.ways; ++w) {
        const Line& l = lines_[base + w];
        if (!l.valid) return static_cast<uint32_t>(base + w);
        if (l.filling) continue;
        if (best == UINT32_MAX || l.last_use < lines_[best].last_use) best = static_cast<uint32_t>(base + w);
    }
    return best;
}

RecordCache::Block RecordCache::resources_for(uint32_t client, const MemRequest& r) const {
    if (down_queue_[client].size() >= kDownQueueLimit) return Block::queue;
    if (r.op == MemOp::write) return Block::none;  // hits, waits on a fill, or goes around
    const uint64_t first = r.address / config_.line_bytes;
    const uint64_t last = (r.address + std::max<uint32_t>(r.bytes, 1) - 1) / config_.line_bytes;
    uint32_t absent = 0, dirty_victims = 0;
    for (uint64_t line = first; line <= last; ++line) {
        if (find(line) >= 0) continue;
        ++absent;
        // Ways of its set this request can take: those not being filled, less the request's
        // own earlier absent lines of the same set.
        uint32_t taken = 0;
        for (uint64_t other = first; other < line; ++other) {
            if (other % sets_ == line % sets_ && find(other) < 0) ++taken;
        }
        const size_t base = static_cast<size_t>(line % sets_) * config_.ways;
        uint32_t free_ways = 0;
        for (size_t w = 0; w < config_.ways; ++w) free_ways += lines_[base + w].filling ? 0 : 1;
        if (free_ways <= taken) return Block::set;
        if (taken == 0) {
            const uint32_t v = victim(line % sets_);
            if (lines_[v].valid && lines_[v].dirty) ++dirty_victims;
        }
    }
    if (dirty_victims > 0 && writeback_buffer_.size() + dirty_victims > config_.writeback_buffer) return Block::writebacks;
    return filling_ + absent <= config_.mshrs ? Block::none : Block::mshrs;
}

uint32_t RecordCache::new_waiter(uint32_t client, const MemRequest& r) {
    const uint32_t id = take_slot(waiters_, free_waiters_);
    waiters_[id] = Waiter{client, MemResponse{r.op, r.tag}, 0, r.op == MemOp::write};
    return id;
}

void RecordCache::send_down(uint32_t client, DownKind kind, uint32_t target, MemOp op, uint64_t address, uint32_t bytes) {
    const uint32_t id = take_slot(down_ops_, free_down_);
    down_ops_[id] = DownOp{kind, target};
    down_queue_[client].push_back(MemRequest{op, address, bytes, id});
}

void RecordCache::buffer_writeback(uint32_t client, uint64_t address) {
    writeback_buffer_.push_back(Writeback{client, address});
}

bool RecordCache::drain_now() const {
    if (writeback_buffer_.empty()) return false;
    if (draining_ || flushing_) return true;
    // Nothing else to send: no fill in flight, nothing queued, no request waiting.
    if (filling_ > 0) return false;
    for (size_t c = 0; c < clients_.size(); ++c) {
        if (!down_queue_[c].empty() || clients_[c].requests->can_pop()) return false;
    }
    return true;
}

void RecordCache::part_done(uint32_t id, uint64_t cycle) {
    Waiter& w = waiters_[id];
    if (--w.parts_left > 0) return;
    ready_.schedule(cycle + config_.hit_latency_cycles, w.client, w.response);
    free_waiters_.push_back(id);
}

void RecordCache::try_accept(uint32_t client, const MemRequest& r, uint64_t cycle) {
    const uint32_t L = config_.line_bytes;
    const uint64_t end = r.address + std::max<uint32_t>(r.bytes, 1);
    const uint64_t first = r.address / L, last = (end - 1) / L;
    const uint32_t id = new_waiter(client, r);
    Waiter& waiter = waiters_[id];
    if (r.op == MemOp::read) array_read(client, r.bytes);
    waiter.parts_left = 1;  // held until every line is looked up
    for (uint64_t line = first; line <= last; ++line) {
        int slot = find(line);
        if (r.op == MemOp::write) {
            if (slot < 0) {  // around the cache: only this line's part of the request
                const uint64_t begin = std::max(r.address, line * L), stop = std::min(end, (line + 1) * L);
                ++write_arounds_;
                ++waiters_[id].parts_left;
                send_down(client, DownKind::around, id, MemOp::write, begin, static_cast<uint32_t>(stop - begin));
                continue;
            }
            Line& l = lines_[static_cast<size_t>(slot)];
            l.last_use = ++use_;
            const uint64_t begin = std::max(r.address, line * L), stop = std::min(end, (line + 1) * L);
            array_write(client, stop - begin);
            if (l.filling) {  // dirtied when its fill lands
                ++merged_misses_;
                ++waiters_[id].parts_left;
                fill_waiters_[static_cast<size_t>(slot)].push_back(id);
            } else {
                ++write_hits_;
                l.dirty = true;
                l.owner = client;
            }
            continue;
        }
        if (slot >= 0) {
            Line& l = lines_[static_cast<size_t>(slot)];
            l.last_use = ++use_;
            if (l.filling) {
                ++merged_misses_;
                ++waiters_[id].parts_left;
                fill_waiters_[static_cast<size_t>(slot)].push_back(id);
            } else {
                ++read_hits_;
                ++*client_read_hits_[client];
            }
            continue;
        }
        const uint32_t v = victim(line % sets_);  // resources_for() saw one
        Line& l = lines_[v];
        if (l.valid && l.dirty) {
            ++writebacks_;
            writeback_bytes_ += L;
            array_read(l.owner, L);
            buffer_writeback(l.owner, l.line * L);
        }
        l = Line{line, ++use_, client, true, false, true};
        ++filling_;
        ++read_misses_;
        ++*client_read_misses_[client];
        ++fills_;
        fill_bytes_ += L;
        array_write(client, L);
        ++waiters_[id].parts_left;
        fill_waiters_[v].push_back(id);
        send_down(client, DownKind::fill, v, MemOp::read, line * L, L);
    }
    part_done(id, cycle);  // the hold; responds now when every line hit
}

void RecordCache::begin_flush() {
    flushing_ = true;
    flush_cursor_ = 0;
}

uint64_t RecordCache::dirty_lines() const {
    uint64_t n = 0;
    for (const Line& l : lines_) n += l.valid && l.dirty ? 1 : 0;
    return n;
}

bool RecordCache::done() const {
    if (!ready_.empty() || filling_ > 0 || flushing_left() || !writeback_buffer_.empty()) return false;
    if (free_waiters_.size() != waiters_.size() || free_down_.size() != down_ops_.size()) return false;
    for (const Fifo<MemRequest>& q : down_queue_) {
        if (!q.empty()) return false;
    }
    return true;
}

RecordCache::Block RecordCache::head_blocked(uint32_t client) const {
    const Link<MemRequest>& in = *clients_[client].requests;
    return in.can_pop() ? resources_for(client, in.front()) : Block::none;
}

void RecordCache::count_stall(Block block, uint64_t cycles) {
    resource_stall_cycles_ += cycles;
    (block == Block::mshrs       ? mshr_stall_cycles_
     : block == Block::set        ? set_stall_cycles_
     : block == Block::writebacks ? writeback_stall_cycles_
                                  : queue_stall_cycles_) += cycles;
}

void RecordCache::tick(uint64_t cycle) {
    bool worked = false, stalled = false;
    const uint32_t n = static_cast<uint32_t>(clients_.size());
    // Fills, write-backs and write-arounds that the memory has answered.
    for (uint32_t c = 0; c < n; ++c) {
        Link<MemResponse>& in = *clients_[c].from_memory;
        while (in.can_pop()) {
            const MemResponse response = in.pop();
            const DownOp op = down_ops_[response.tag];
            free_down_.push_back(response.tag);
            worked = true;
            if (op.kind == DownKind::fill) {
                Line& l = lines_[op.target];
                l.filling = false;
                --filling_;
                std::vector<uint32_t>& list = fill_waiters_[op.target];
                for (const uint32_t w : list) {
                    if (waiters_[w].write) {
                        l.dirty = true;
                        l.owner = waiters_[w].client;
                    }
                    part_done(w, cycle);
                }
                list.clear();
            } else if (op.kind == DownKind::around) {
                part_done(op.target, cycle);
            }
        }
    }
    bool response_stall = false;
    if (ready_.deliver(cycle, [&](uint32_t c) -> Link<MemResponse>& { return *clients_[c].responses; }, response_stall)) {
        worked = true;
    }
    if (response_stall) {
        ++response_stall_cycles_;
        stalled = true;
    }
    // Lookups: the head of each client's link, round-robin, `ports` a cycle.
    Block blocked = Block::none;
    next_client_ = serve_round_robin(next_client_, n, config_.ports, [&](size_t c) {
        Link<MemRequest>& in = *clients_[c].requests;
        if (!in.can_pop()) return false;
        const Block block = resources_for(static_cast<uint32_t>(c), in.front());
        if (block != Block::none) {
            if (blocked == Block::none) blocked = block;
            if (block == Block::writebacks) draining_ = true;  // a miss waits for the buffer's room
            return false;
        }
        try_accept(static_cast<uint32_t>(c), in.front(), cycle);
        in.pop();
        worked = true;
        return true;
    });
    if (blocked != Block::none) {
        count_stall(blocked, 1);
        stalled = true;
    }
    // The end-of-frame flush: a dirty line's write-back per port and cycle.
    for (uint32_t k = 0; k < config_.ports && flushing_left(); ++flush_cursor_) {
        Line& l = lines_[flush_cursor_];
        if (!l.valid || !l.dirty) continue;
        if (writeback_buffer_.size() >= config_.writeback_buffer) break;
        l.dirty = false;
        ++flush_writebacks_;
        writeback_bytes_ += config_.line_bytes;
        array_read(l.owner, config_.line_bytes);
        buffer_writeback(l.owner, l.line * config_.line_bytes);
        ++k;
        worked = true;
    }
    // What the lookups and the flush sent, to the memory in the same cycle.
    for (uint32_t c = 0; c < n; ++c) {
        Fifo<MemRequest>& q = down_queue_[c];
        while (!q.empty() && clients_[c].to_memory->can_push()) {
            clients_[c].to_memory->push(q.front());
            q.pop_front();
            worked = true;
        }
    }
    // Write-backs: all at once when the buffer fills (their rows together), or when nothing
    // else is waiting for the memory.
    if (writeback_buffer_.size() >= config_.writeback_buffer) draining_ = true;
    if (drain_now()) {
        while (!writeback_buffer_.empty()) {
            const Writeback w = writeback_buffer_.front();
            if (!down_queue_[w.client].empty() || !clients_[w.client].to_memory->can_push()) break;
            send_down(w.client, DownKind::writeback, 0, MemOp::write, w.address, config_.line_bytes);
            clients_[w.client].to_memory->push(down_queue_[w.client].front());
            down_queue_[w.client].pop_front();
            writeback_buffer_.pop_front();
            worked = true;
        }
        if (writeback_buffer_.empty()) draining_ = false;
    }
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : done() ? UnitState::idle : UnitState::busy);
    if (worked) stay_awake();
}

Unit::Quiet RecordCache::quiet(uint64_t from) {
    const Quiet active{from, state(), false};
    quiet_block_ = Block::none;
    quiet_response_stall_ = false;
    if (flushing_left()) return active;
    if (writeback_buffer_.size() >= config_.writeback_buffer || drain_now()) {
        const Writeback& w = writeback_buffer_.front();
        if (down_queue_[w.client].empty() && !clients_[w.client].to_memory->full()) return active;
    }
    uint64_t until = UINT64_MAX;
    for (uint32_t c = 0; c < clients_.size(); ++c) {
        if (clients_[c].from_memory->can_pop()) return active;
        if (!down_queue_[c].empty() && !clients_[c].to_memory->full()) return active;
    }
    if (!ready_.empty()) {
        const DueResponses::Due& r = ready_.next();
        if (r.cycle > from) {
            until = r.cycle;
        } else if (!clients_[r.client].responses->full()) {
            return active;
        } else {
            quiet_response_stall_ = true;  // until its client pops
        }
    }
    // A blocked head waits for a fill's response or a pop of a memory link: both wake it.
    for (size_t k = 0, c = next_client_; k < clients_.size(); ++k, c = c + 1 == clients_.size() ? 0 : c + 1) {
        if (!clients_[c].requests->can_pop()) continue;
        const Block block = head_blocked(static_cast<uint32_t>(c));
        if (block == Block::none) return active;
        if (quiet_block_ == Block::none) quiet_block_ = block;
    }
    const UnitState s = quiet_response_stall_ || quiet_block_ != Block::none ? UnitState::stalled
                        : done()                                        ? UnitState::idle
                                                                        : UnitState::busy;
    return Quiet{until, s, false};
}

void RecordCache::skip(uint64_t cycles) {
    if (quiet_response_stall_) response_stall_cycles_ += cycles;
    if (quiet_block_ != Block::none) count_stall(quiet_block_, cycles);
}

std::string RecordCache::waiting_on() const {
    if (filling_ > 0) return std::to_string(filling_) + " line fill(s) from the memory";
    if (!writeback_buffer_.empty()) return std::to_string(writeback_buffer_.size()) + " write-back(s) to drain";
    if (!ready_.empty()) return "room for " + std::to_string(ready_.size()) + " response(s)";
    if (flushing_left()) return "the flush of dirty lines";
    return "requests from its clients";
}

}  // namespace hab::ctl

#include "hw_model/controller/pyramid_memory.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

void declare_parameters(Parameters<MemoryConfig>& p) {
    p.whole("banks", &MemoryConfig::banks, 1, 1024, "banks of the flat memory");
    p.whole("latency_cycles", &MemoryConfig::latency_cycles, 1, kMaxCount, "accept -> response pushed, one beat");
    p.whole("bytes_per_cycle", &MemoryConfig::bytes_per_cycle, 1, kMaxCount, "data bus: one beat");
    p.whole("bank_busy_cycles", &MemoryConfig::bank_busy_cycles, 1, kMaxCount, "a bank's recovery after an access");
    p.whole("bank_interleave_bytes", &MemoryConfig::bank_interleave_bytes, 1, kMaxCount, "bank interleaving granule");
    // The keys below came after the flat memory: each is written to the resolved configuration
    // only when it is not its default, so a flat memory's configuration (and its hash) is what
    // it was before they existed.
    p.choice("kind", &MemoryConfig::kind, {"flat", "dram"},
             "the timing model; `dram` reads `memory.dram` (see [DRAM](#dram)), the keys above then do not apply")
        .written_unless_default(&MemoryConfig::kind);
    p.flag("record_depth_words", &MemoryConfig::record_depth_words,
           "false: records without the 8 bytes of depth min/max (nothing reads them); timing and traffic only")
        .written_unless_default(&MemoryConfig::record_depth_words);
    p.flag("record_min_max", &MemoryConfig::record_min_max,
           "false: records without the per-channel min and max (6 words): an accumulation buffer's record "
           "(`m = 0` only; refused for `m > 0`, whose criteria read them); timing and traffic only")
        .written_unless_default(&MemoryConfig::record_min_max);
    p.choice("record_order", &MemoryConfig::record_order, {"raster", "level"},
             "the order of the per-pixel regions; `level`: a level's points one slice each, which the level store "
             "holds with the level (see the address map)")
        .written_unless_default(&MemoryConfig::record_order);
    p.group("dram", &MemoryConfig::dram)
        .accepted_when([](const MemoryConfig& c) { return c.kind == "dram"; }, "only applies to \"kind\": \"dram\"")
        .written_when([](const MemoryConfig& c) { return c.kind == "dram"; });
    p.group("sram", &MemoryConfig::sram).written_when([](const MemoryConfig& c) { return c.sram.bytes > 0; });
    p.group("cache", &MemoryConfig::cache).written_when([](const MemoryConfig& c) { return c.cache.bytes > 0; });
    p.check([](ConfigReader& r, const MemoryConfig& c) {
        try {
            check_cache_config(c.cache);
        } catch (const std::invalid_argument& error) {
            r.fail(r.key_path("cache.bytes"), error.what());
        }
    });
    p.check([](ConfigReader& r, const MemoryConfig& c) {
        if (c.kind != "dram") return;
        try {
            check_dram_config(c.dram);
        } catch (const std::invalid_argument& error) {
            r.fail(r.path(), error.what());
        }
    });
}

PyramidMemory::PyramidMemory(std::string name, const MemoryConfig& config, std::vector<Client> clients, StatsScope stats,
                             double clock_mhz)
    : Unit(std::move(name)),
      config_(config),
      clients_(std::move(clients)),
      bank_free_(config.banks, 0),
      reads_(stats.counter("reads")),
      writes_(stats.counter("writes")),
      read_bytes_(stats.counter("read_bytes")),
      write_bytes_(stats.counter("write_bytes")),
      bank_conflict_cycles_(stats.counter("bank_conflict_cycles")),
      bus_busy_cycles_(stats.counter("bus_busy_cycles")),
      response_stall_cycles_(stats.counter("response_stall_cycles")) {
    if (config_.banks < 1 || config_.bytes_per_cycle < 1 || config_.latency_cycles < 1 || config_.bank_interleave_bytes < 1) {
        throw std::invalid_argument("memory: banks, bytes_per_cycle, latency_cycles and bank_interleave_bytes must be >= 1");
    }
    if (clients_.size() > 64) throw std::invalid_argument("memory: at most 64 clients");
    const auto pow2 = [](uint32_t v) { return (v & (v - 1)) == 0; };
    power_of_two_ = pow2(config_.banks) && pow2(config_.bank_interleave_bytes);
    while ((uint64_t{1} << interleave_shift_) < config_.bank_interleave_bytes) ++interleave_shift_;
    for (const Client& c : clients_) {
        consumes(*c.requests);
        produces(*c.responses);
        requests_.push_back(c.requests);
        responses_.push_back(c.responses);
        client_counters_.push_back(ClientCounters{&stats.counter(c.name + ".reads"),
                                                  &stats.counter(c.name + ".writes"),
                                                  &stats.counter(c.name + ".read_bytes"),
                                                  &stats.counter(c.name + ".write_bytes"),
                                                  &stats.counter(c.name + ".bank_conflict_cycles")});
    }
    if (config_.kind == "dram") {
        dram_ = std::unique_ptr<Dram>(new Dram{DramTiming(config_.dram, clock_mhz), {}, 0,
                                               stats.counter("dram.row_hits"),
                                               stats.counter("dram.row_misses"),
                                               stats.counter("dram.row_conflicts"),
                                               stats.counter("dram.refresh_waits"),
                                               stats.counter("dram.queue_full_cycles"),
                                               stats.counter("dram.read_bursts"),
                                               stats.counter("dram.write_bursts"),
                                               {}});
        for (const Client& c : clients_) {
            const std::string prefix = "dram." + c.name + ".";
            dram_->clients.push_back({&stats.counter(prefix + "activates"), &stats.counter(prefix + "read_bursts"),
                                      &stats.counter(prefix + "write_bursts")});
        }
    }
}

void PyramidMemory::tick_dram(uint64_t cycle) {
    Dram& d = *dram_;
    bool worked = false, stalled = false;
    while (!d.in_flight.empty() && d.in_flight.top().first.complete_cycle <= cycle) {
        if (!push_response(d.in_flight.top().first)) {
            stalled = true;
            break;
        }
        d.in_flight.pop();
        worked = true;
    }
    const size_t n = requests_.size();
    bool visible = false;
    for (size_t k = 0, c = next_client_; k < n; ++k, c = c + 1 == n ? 0 : c + 1) {
        Link<MemRequest>& in = *requests_[c];
        if (in.head_ready_cycle() > cycle) continue;
        visible = true;
        if (d.in_flight.size() >= config_.dram.queue_depth) break;
        const MemRequest request = in.pop();
        const DramTiming::Access a = d.timing.access(cycle, request.address, request.bytes, request.op == MemOp::write);
        (a.row == DramTiming::Row::hit ? d.row_hits : a.row == DramTiming::Row::miss ? d.row_misses : d.row_conflicts) += 1;
        const Dram::ClientBursts& mine = d.clients[c];
        *mine.activates += a.row == DramTiming::Row::hit ? 0 : 1;
        (request.op == MemOp::write ? d.write_bursts : d.read_bursts) += a.bursts;
        *(request.op == MemOp::write ? mine.write_bursts : mine.read_bursts) += a.bursts;
        d.refresh_waits += a.refresh_wait ? 1 : 0;
        d.in_flight.push({InFlight{std::max(a.done, cycle + 1), static_cast<uint32_t>(c), MemResponse{request.op, request.tag}},
                          d.taken++});
        watched_in_flight_ += client_free_running_[c] ^ 1;
        count_request(c, request);
        next_client_ = c + 1 == n ? 0 : c + 1;
        worked = true;
        visible = false;
        break;
    }
    if (visible) {  // a request waits for room in the queue
        ++d.queue_full_cycles;
        stalled = true;
    }
    bus_busy_cycles_ = d.timing.data_bus_cycles();  // summed over the channels
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : d.in_flight.empty() ? UnitState::idle : UnitState::busy);
}

PyramidMemory::Examined PyramidMemory::examine_dram(uint64_t cycle) const {
    const Dram& d = *dram_;
    Examined q;
    q.until = UINT64_MAX;
    if (!d.in_flight.empty()) {
        const InFlight& f = d.in_flight.top().first;
        if (f.complete_cycle > cycle) {
            q.until = f.complete_cycle;
        } else if (!responses_[f.client]->full()) {
            q.until = cycle;
            return q;
        } else {
            q.response_stall = true;
        }
    }
    bool waiting = false;
    for (const Link<MemRequest>* in : requests_) {
        if (!in->can_pop()) continue;
        if (d.in_flight.size() < config_.dram.queue_depth) {
            q.until = cycle;  // a request to take
            return q;
        }
        waiting = true;
    }
    q.bus_busy = false;
    q.blocked = waiting ? 1 : 0;  // skip(): queue-full cycles, not bank conflicts
    q.state = q.response_stall || waiting ? UnitState::stalled : d.in_flight.empty() ? UnitState::idle : UnitState::busy;
    return q;
}

void PyramidMemory::grow_in_flight() {
    std::vector<InFlight> bigger(in_flight_.empty() ? 64 : in_flight_.size() * 2);
    for (size_t i = 0; i < size_; ++i) bigger[i] = in_flight_[(head_ + i) & mask_];
    in_flight_ = std::move(bigger);
    head_ = 0;
    mask_ = in_flight_.size() - 1;
}

void PyramidMemory::tick(uint64_t cycle) {
    if (client_free_running_.empty()) {  // the clients are bound by now (Simulator::start())
        for (const Client& c : clients_) {
            const Unit* producer = c.requests->producer();
            client_free_running_.push_back(producer != nullptr && producer->free_running() ? 1 : 0);
        }
    }
    if (dram_) {
        tick_dram(cycle);
        return;
    }
    bool worked = false;
    bool stalled = false;
    // Responses due now, in order of completion. (Locals: the stores through the links' and
    // the statistics' pointers do not force them to be reloaded.)
    size_t size = size_;
    if (size > 0) {
        size_t head = head_;
        const size_t mask = mask_;
        const InFlight* const ring = in_flight_.data();
        while (size > 0) {
            const InFlight& f = ring[head];
            if (f.complete_cycle > cycle) break;
            if (!push_response(f)) {
                stalled = true;
                break;
            }
            head = (head + 1) & mask;
            --size;
            worked = true;
        }
        head_ = head;
        size_ = size;
    }
    // Start at most one request: the bus carries one beat per cycle.
    if (bus_free_ > cycle) {
        ++bus_busy_cycles_;
        worked = true;
    } else {
        const size_t n = requests_.size();
        size_t c = next_client_;
        for (size_t k = 0; k < n; ++k) {
            Link<MemRequest>& in = *requests_[c];
            if (in.head_ready_cycle() <= cycle) {  // can_pop()
                const uint32_t bank = bank_of(in.front().address);
                if (bank_free_[bank] > cycle) {
                    ++bank_conflict_cycles_;
                    ++*client_counters_[c].bank_conflict_cycles;
                    stalled = true;
                } else {
                    const MemRequest request = in.pop();
                    const uint64_t beats = beats_of(request.bytes);
                    bus_free_ = cycle + beats;
                    bank_free_[bank] = cycle + std::max<uint64_t>(config_.bank_busy_cycles, beats);
                    push_in_flight(InFlight{cycle + config_.latency_cycles + beats - 1, static_cast<uint32_t>(c),
                                            MemResponse{request.op, request.tag}});
                    watched_in_flight_ += client_free_running_[c] ^ 1;
                    count_request(c, request);
                    next_client_ = c + 1 == n ? 0 : c + 1;
                    worked = true;
                    stalled = false;
                    break;
                }
            }
            if (++c == n) c = 0;
        }
    }
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : size_ == 0 ? UnitState::idle : UnitState::busy);
    // The common case of a busy memory: a response due next cycle with room for it.
    if (size_ > 0) {
        const InFlight& f = in_flight_[head_];
        if (f.complete_cycle <= cycle + 1 && !responses_[f.client]->full()) stay_awake();
    }
}

PyramidMemory::Examined PyramidMemory::examine(uint64_t cycle) const {
    if (dram_) return examine_dram(cycle);
    Examined q;
    q.until = UINT64_MAX;
    const auto bound = [&](uint64_t c) { q.until = std::min(q.until, c); };
    if (size_ > 0) {
        const InFlight& f = front();
        if (f.complete_cycle > cycle) {
            bound(f.complete_cycle);
        } else if (!responses_[f.client]->full()) {
            q.until = cycle;  // a response to push
            return q;
        } else {
            q.response_stall = true;  // until its client pops (an event of another unit)
        }
    }
    if (bus_free_ > cycle) {
        q.bus_busy = true;
        bound(bus_free_);
    } else {
        for (size_t c = 0; c < requests_.size(); ++c) {
            const Link<MemRequest>& in = *requests_[c];
            if (!in.can_pop()) continue;
            const uint64_t bank_free = bank_free_[bank_of(in.front().address)];
            if (bank_free <= cycle) {
                q.until = cycle;  // a request to start
                return q;
            }
            q.blocked |= uint64_t{1} << c;
            bound(bank_free);
        }
    }
    const bool stalled = q.response_stall || q.blocked != 0;
    q.state = q.bus_busy ? UnitState::busy : stalled ? UnitState::stalled : size_ == 0 ? UnitState::idle : UnitState::busy;
    return q;
}

Unit::Quiet PyramidMemory::quiet(uint64_t from) {
    quiet_ = examine(from);
    return Quiet{quiet_.until, quiet_.state, false};
}

void PyramidMemory::skip(uint64_t n) {
    const Examined& q = quiet_;
    if (dram_) {
        if (q.response_stall) response_stall_cycles_ += n;
        if (q.blocked != 0) dram_->queue_full_cycles += n;
        return;
    }
    if (q.response_stall) response_stall_cycles_ += n;
    if (q.bus_busy) bus_busy_cycles_ += n;
    for (size_t c = 0; c < client_counters_.size(); ++c) {
        if ((q.blocked >> c & 1) == 0) continue;
        bank_conflict_cycles_ += n;
        *client_counters_[c].bank_conflict_cycles += n;
    }
}

bool PyramidMemory::done() const { return watched_in_flight_ == 0; }

std::string PyramidMemory::waiting_on() const {
    if (dram_) {
        if (dram_->in_flight.empty()) return "requests from its clients";
        return std::to_string(dram_->in_flight.size()) + " DRAM access(es) in flight, next completes at cycle " +
               std::to_string(dram_->in_flight.top().first.complete_cycle);
    }
    if (size_ == 0) return "requests from its clients";
    return std::to_string(size_) + " access(es) in flight, next completes at cycle " + std::to_string(front().complete_cycle);
}

}  // namespace hab::ctl

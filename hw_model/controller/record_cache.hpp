#pragma once
// RecordCache: an on-chip write-back cache of the records on their way to the pyramid memory
// (memory.cache, docs/controller.md#record-cache), the colour cache of a GPU's raster back end.
// It sits below the level store's router (when there is one) and above the flat or DRAM
// memory, so it sees exactly the accesses that would reach that memory. Timing only: the
// records' values live in the PyramidStore.
// - Set-associative, LRU, `line_bytes` lines; a request touches every line its bytes cover.
// - A read of an absent line allocates it (the LRU way that is not being filled; a dirty
//   victim is written back) and fills it with one read of `line_bytes`; a second access to a
//   line being filled waits for that fill (at most `mshrs` lines filling at once).
// - A write to a present line dirties it; a write to an absent line goes around the cache
//   (its bytes to the memory, no fill of the rest of the line), so a record written without
//   being read first (a scatter to a level store) costs what it did without a cache.
// - Dirty victims wait in a write-back buffer of `writeback_buffer` lines; when it is full they
//   drain to the memory one after the other ahead of new misses (their rows together, as a
//   memory controller's write drain), and whenever nothing else waits for the memory. A fill
//   does not search the buffer (timing only: the line's row is read again).
// - A request's response is pushed `hit_latency_cycles` after its last line is ready.
// - At the end of a frame the controller calls begin_flush(): every dirty line is written
//   back (counted in flush_writebacks), one line a cycle per port.
// Fills, write-backs and write-arounds go to the memory on the link of the client whose access
// caused them (a flush's on the client that last dirtied the line), so the memory's per-client
// traffic still says which unit it serves.
// Statistics under "cache.": read_hits, read_misses, write_hits, write_arounds (lines),
// merged_misses, fills, writebacks, flush_writebacks, read_bytes / write_bytes (bytes read out
// of its array: reads and write-backs; written into it: writes that land and fills; its
// energy), fill_bytes / writeback_bytes, resource_stall_cycles (a head not taken; split into
// mshr_, set_, writeback_ and queue_stall_cycles by the first blocked head's cause), response_stall_cycles, per
// client cache.<client>.read_hits|read_misses|read_bytes|write_bytes (fills on the client that
// missed, write-backs on the line's owner).
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/controller/fifo.hpp"
#include "hw_model/controller/memory_ports.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

struct CacheConfig {
    uint64_t bytes = 0;  // 0: none
    uint32_t line_bytes = 64;
    uint32_t ways = 8;
    uint32_t ports = 2;               // lookups started per cycle
    uint32_t hit_latency_cycles = 2;  // lookup -> response pushed
    uint32_t mshrs = 64;              // lines being filled at once
    uint32_t writeback_buffer = 256;  // dirty victims held (16 KiB of 64-byte lines), drained together
    // Energy per bit of its array (read: hits and write-backs out; write: fills and writes in);
    // 0: Horowitz's figure for `bytes` (memory_energy.hpp).
    double read_pj_per_bit = 0;
    double write_pj_per_bit = 0;
};
void declare_parameters(Parameters<CacheConfig>& p);
// std::invalid_argument when `bytes` is not a whole number of sets of `ways` lines.
void check_cache_config(const CacheConfig& config);

class RecordCache : public Unit {
public:
    struct Client {
        std::string name;
        Link<MemRequest>* requests;     // from the client (or the router)
        Link<MemResponse>* responses;   // to it
        Link<MemRequest>* to_memory;    // fills, write-backs, write-arounds
        Link<MemResponse>* from_memory;
    };
    RecordCache(std::string name, const CacheConfig& config, std::vector<Client> clients, StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override;
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

    // Writes every dirty line back; done() is false until they are written.
    void begin_flush();
    uint64_t dirty_lines() const;

private:
    struct Line {
        uint64_t line = 0;  // address / line_bytes
        uint64_t last_use = 0;
        uint32_t owner = 0;  // the client that allocated or last dirtied it
        bool valid = false;
        bool dirty = false;
        bool filling = false;
    };
    struct Waiter {  // a client's request with lines still to come
        uint32_t client = 0;
        MemResponse response;
        uint32_t parts_left = 0;
        bool write = false;
    };
    enum class DownKind : uint8_t { fill, writeback, around };
    struct DownOp {
        DownKind kind = DownKind::fill;
        uint32_t target = 0;  // fill: the line's slot; around: the waiter
    };

    // Why a request cannot be taken this cycle.
    enum class Block : uint8_t { none, mshrs, set, queue, writebacks };
    void try_accept(uint32_t client, const MemRequest& request, uint64_t cycle);  // resources_for() said none
    Block resources_for(uint32_t client, const MemRequest& request) const;
    uint32_t victim(uint64_t set) const;  // UINT32_MAX: every way is being filled
    int find(uint64_t line) const;        // the slot holding `line`, -1 when absent
    uint32_t new_waiter(uint32_t client, const MemRequest& request);
    void part_done(uint32_t waiter, uint64_t cycle);
    void send_down(uint32_t client, DownKind kind, uint32_t target, MemOp op, uint64_t address, uint32_t bytes);
    bool flushing_left() const { return flushing_ && flush_cursor_ < lines_.size(); }
    Block head_blocked(uint32_t client) const;
    void count_stall(Block block, uint64_t cycles);
    void buffer_writeback(uint32_t client, uint64_t address);
    bool drain_now() const;
    void array_read(uint32_t client, uint64_t bytes);
    void array_write(uint32_t client, uint64_t bytes);

    CacheConfig config_;
    std::vector<Client> clients_;
    uint64_t sets_ = 0;
    std::vector<Line> lines_;                      // sets_ x ways, set-major
    std::vector<std::vector<uint32_t>> fill_waiters_;  // per slot: waiters of its fill
    std::vector<Waiter> waiters_;
    std::vector<uint32_t> free_waiters_;
    std::vector<DownOp> down_ops_;
    std::vector<uint32_t> free_down_;
    std::vector<Fifo<MemRequest>> down_queue_;  // per client: waiting for room on to_memory
    struct Writeback {
        uint32_t client;
        uint64_t address;
    };
    Fifo<Writeback> writeback_buffer_;
    bool draining_ = false;
    DueResponses ready_;
    uint32_t filling_ = 0;
    uint64_t use_ = 0;
    size_t next_client_ = 0;
    bool flushing_ = false;
    size_t flush_cursor_ = 0;
    Block quiet_block_ = Block::none;
    bool quiet_response_stall_ = false;

    uint64_t& read_hits_;
    uint64_t& read_misses_;
    uint64_t& write_hits_;
    uint64_t& write_arounds_;
    uint64_t& merged_misses_;
    uint64_t& fills_;
    uint64_t& writebacks_;
    uint64_t& flush_writebacks_;
    uint64_t& read_bytes_;
    uint64_t& write_bytes_;
    uint64_t& fill_bytes_;
    uint64_t& writeback_bytes_;
    uint64_t& resource_stall_cycles_;
    uint64_t& mshr_stall_cycles_;
    uint64_t& set_stall_cycles_;
    uint64_t& queue_stall_cycles_;
    uint64_t& writeback_stall_cycles_;
    uint64_t& response_stall_cycles_;
    std::vector<uint64_t*> client_read_hits_;
    std::vector<uint64_t*> client_read_misses_;
    std::vector<uint64_t*> client_read_bytes_;
    std::vector<uint64_t*> client_write_bytes_;
};

}  // namespace hab::ctl

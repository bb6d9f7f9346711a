// The simulation kernel and the memory's timing, against figures derived from the
// configuration: link latency exactly as configured, back-pressure and its stall count, wiring
// checks, the watchdog, independent simulators; an isolated memory access takes exactly the
// configured latency, the peak rate is the configured bandwidth, bank conflicts serialize.
#include <catch2/catch.hpp>

#include <map>
#include <set>
#include <optional>
#include <string>
#include <vector>

#include "hw_model/controller/config.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pyramid_memory.hpp"
#include "hw_model/controller/renderer_port.hpp"
#include "tests/memory_client.hpp"
#include "tests/support.hpp"
#include "hw_model/controller/simulator.hpp"

using namespace hab::ctl;
using hab::test::all_done;
using hab::test::MemoryClient;

namespace {

// Pushes `count` integers, one per cycle when there is room; counts the cycles it had to wait.
class Producer : public Unit {
public:
    Producer(std::string name, Link<int>& out, int count) : Unit(std::move(name)), out_(out), count_(count) { produces(out_); }
    void tick(uint64_t cycle) override {
        if (sent_ == count_) {
            set_state(UnitState::idle);
            return;
        }
        if (!out_.can_push()) {
            set_state(UnitState::stalled);
            return;
        }
        out_.push(sent_++);
        push_cycles.push_back(cycle);
        set_state(UnitState::busy);
    }
    std::string waiting_on() const override { return "room in link '" + out_.name() + "'"; }
    bool done() const override { return sent_ == count_; }
    std::vector<uint64_t> push_cycles;

private:
    Link<int>& out_;
    int count_;
    int sent_ = 0;
};

// Pops one integer per cycle from cycle `start` on; records when each became visible.
class Consumer : public Unit {
public:
    Consumer(std::string name, Link<int>& in, int expected, uint64_t start = 0)
        : Unit(std::move(name)), in_(in), expected_(expected), start_(start) {
        consumes(in_);
    }
    void tick(uint64_t cycle) override {
        if (cycle >= start_ && in_.can_pop()) {
            values.push_back(in_.pop());
            pop_cycles.push_back(cycle);
            set_state(UnitState::busy);
        } else {
            set_state(UnitState::idle);
        }
    }
    std::string waiting_on() const override { return "items on '" + in_.name() + "'"; }
    bool done() const override { return static_cast<int>(values.size()) == expected_; }
    std::vector<int> values;
    std::vector<uint64_t> pop_cycles;

private:
    Link<int>& in_;
    int expected_;
    uint64_t start_;
};

// Pushes as many integers per cycle as the link takes.
class BurstProducer : public Unit {
public:
    BurstProducer(std::string name, Link<int>& out, int count) : Unit(std::move(name)), out_(out), count_(count) {
        produces(out_);
    }
    void tick(uint64_t) override {
        bool pushed = false;
        while (sent_ < count_ && out_.can_push()) {
            out_.push(sent_++);
            pushed = true;
        }
        set_state(pushed ? UnitState::busy : sent_ < count_ ? UnitState::stalled : UnitState::idle);
    }
    std::string waiting_on() const override { return "room"; }
    bool done() const override { return sent_ == count_; }

private:
    Link<int>& out_;
    int count_;
    int sent_ = 0;
};

// Pops everything visible each cycle and records how many per cycle.
class GreedyConsumer : public Unit {
public:
    GreedyConsumer(std::string name, Link<int>& in, int expected) : Unit(std::move(name)), in_(in), expected_(expected) {
        consumes(in_);
    }
    void tick(uint64_t cycle) override {
        while (in_.can_pop()) {
            in_.pop();
            ++per_cycle[cycle];
            ++received;
        }
        set_state(UnitState::busy);
    }
    std::string waiting_on() const override { return "items"; }
    bool done() const override { return received == expected_; }
    std::map<uint64_t, int> per_cycle;
    int received = 0;

private:
    Link<int>& in_;
    int expected_;
};

struct MemoryBench {
    Simulator sim;
    MemoryClient* client;
    MemoryBench(const MemoryConfig& config, std::vector<MemRequest> requests, LinkParams request_link, LinkParams response_link) {
        auto& req = sim.add_link<MemRequest>("requests", request_link);
        auto& resp = sim.add_link<MemResponse>("responses", response_link);
        client = &sim.add_unit<MemoryClient>("client", req, resp, std::move(requests));
        sim.add_unit<PyramidMemory>("memory", config, std::vector<PyramidMemory::Client>{{"client", &req, &resp}}, StatsScope(sim.stats(), "memory"),
                                    1000.0 / config.dram.tck_ns);  // a DRAM's timing counts one cycle per DRAM clock
    }
    void run() {
        sim.run([&] { return all_done(sim); }, 100000);
    }
};

TEST_CASE("statistics are scoped by the unit's instance: two memories in one simulator count apart", "[controller][kernel][stats]") {
    Simulator sim;
    const MemoryConfig config;
    const auto add_memory = [&](const std::string& name, std::vector<MemRequest> requests) {
        auto& req = sim.add_link<MemRequest>(name + ".requests", LinkParams{1, 1, 4});
        auto& resp = sim.add_link<MemResponse>(name + ".responses", LinkParams{1, 1, 4});
        sim.add_unit<MemoryClient>(name + ".client", req, resp, std::move(requests));
        sim.add_unit<PyramidMemory>(name, config, std::vector<PyramidMemory::Client>{{"client", &req, &resp}},
                                    StatsScope(sim.stats(), name), 1000.0);
    };
    add_memory("near", {MemRequest{MemOp::read, 0, 48, 0}});
    add_memory("far", {MemRequest{MemOp::read, 0, 48, 0}, MemRequest{MemOp::write, 64, 48, 1}});
    sim.run([&] { return all_done(sim); }, 10000);
    CHECK(sim.stats().get("near.reads") == 1);
    CHECK(sim.stats().get("far.reads") == 1);
    CHECK(sim.stats().get("far.writes") == 1);
    CHECK(sim.stats().get("near.client.read_bytes") == 48);
    CHECK(sim.stats().get("far.client.write_bytes") == 48);
    // A second instance in the same scope collides, naming the counter.
    Simulator other;
    auto& req = other.add_link<MemRequest>("r", LinkParams{});
    auto& resp = other.add_link<MemResponse>("s", LinkParams{});
    other.add_unit<PyramidMemory>("a", config, std::vector<PyramidMemory::Client>{{"c", &req, &resp}},
                                  StatsScope(other.stats(), "memory"), 1000.0);
    CHECK_THROWS_WITH(other.add_unit<PyramidMemory>("b", config, std::vector<PyramidMemory::Client>{},
                                                    StatsScope(other.stats(), "memory"), 1000.0),
                      Catch::Contains("'memory.reads' is registered twice"));
}

TEST_CASE("frame counters are shared by every unit that adds to them, and never alias a unit's counter", "[controller][kernel][stats]") {
    StatsRegistry stats;
    const StatsScope a(stats, "a"), b(stats, "b");
    uint64_t& total_a = a.frame_counter("points.interpolated");
    uint64_t& total_b = b.frame_counter("points.interpolated");
    total_a += 2;
    total_b += 3;
    CHECK(&total_a == &total_b);
    CHECK(stats.get("points.interpolated") == 5);
    a.counter("reads") = 7;
    CHECK(stats.get("a.reads") == 7);
    CHECK_THROWS_WITH(stats.frame_counter("a.reads"), Catch::Contains("registered twice"));
    CHECK_THROWS_WITH(stats.add_counter("points.interpolated"), Catch::Contains("registered twice"));
}

}  // namespace

TEST_CASE("an item pushed at cycle c is visible exactly at c + latency", "[controller][kernel][timing]") {
    for (uint32_t latency : {1u, 2u, 5u}) {
        Simulator sim;
        auto& link = sim.add_link<int>("l", LinkParams{latency, 1, 16});
        auto& producer = sim.add_unit<Producer>("producer", link, 3);
        auto& consumer = sim.add_unit<Consumer>("consumer", link, 3);
        sim.run([&] { return all_done(sim); }, 1000);
        REQUIRE(producer.push_cycles == std::vector<uint64_t>{0, 1, 2});
        INFO("latency " << latency);
        CHECK(consumer.pop_cycles == std::vector<uint64_t>{latency, latency + 1, latency + 2});
        CHECK(consumer.values == std::vector<int>{0, 1, 2});
    }
}

TEST_CASE("a full link stalls its producer and the stall cycles are counted", "[controller][kernel][timing]") {
    // Capacity 2, the consumer starts popping at cycle 10: the producer pushes at 0 and 1,
    // stalls in cycles 2..9 (8 cycles) and, since consumers tick first, refills the slot freed
    // at cycle 10 in cycle 10.
    Simulator sim;
    auto& link = sim.add_link<int>("fifo", LinkParams{1, 1, 2});
    auto& producer = sim.add_unit<Producer>("producer", link, 5);
    sim.add_unit<Consumer>("consumer", link, 5, 10);
    sim.run([&] { return all_done(sim); }, 1000);
    CHECK(producer.push_cycles == std::vector<uint64_t>{0, 1, 10, 11, 12});
    CHECK(sim.stats().get("unit.producer.stall_cycles") == 8);
    CHECK(link.peak_occupancy() == 2);
}

TEST_CASE("pushing into a full link or beyond its bandwidth fails loudly, naming the link", "[controller][kernel]") {
    Simulator sim;
    auto& link = sim.add_link<int>("narrow", LinkParams{1, 1, 1});
    for (const auto& l : sim.links()) l->begin_cycle(0);
    link.push(1);
    CHECK(!link.can_push());
    CHECK_THROWS_WITH(link.push(2), Catch::Contains("link 'narrow'") && Catch::Contains("full"));
    auto& wide = sim.add_link<int>("wide", LinkParams{1, 2, 8});
    wide.begin_cycle(0);
    wide.push(1);
    wide.push(2);
    CHECK_THROWS_WITH(wide.push(3), Catch::Contains("link 'wide'") && Catch::Contains("bandwidth"));
    CHECK_THROWS_WITH(wide.pop(), Catch::Contains("link 'wide'"));  // not visible before c + latency
}

TEST_CASE("start-up checks that every link has exactly one producer and one consumer", "[controller][kernel]") {
    {
        Simulator sim;
        auto& link = sim.add_link<int>("dangling", LinkParams{});
        sim.add_unit<Producer>("producer", link, 1);
        CHECK_THROWS_WITH(sim.start(), Catch::Contains("link 'dangling' has no consumer"));
    }
    {
        Simulator sim;
        auto& link = sim.add_link<int>("orphan", LinkParams{});
        sim.add_unit<Consumer>("consumer", link, 1);
        CHECK_THROWS_WITH(sim.start(), Catch::Contains("link 'orphan' has no producer"));
    }
    {
        Simulator sim;
        auto& link = sim.add_link<int>("shared", LinkParams{});
        sim.add_unit<Producer>("a", link, 1);
        CHECK_THROWS_WITH(sim.add_unit<Producer>("b", link, 1), Catch::Contains("link 'shared'") && Catch::Contains("second producer"));
    }
    {
        Simulator sim;
        sim.add_link<int>("unused", LinkParams{});
        CHECK_THROWS_WITH(sim.start(), Catch::Contains("link 'unused' has neither"));
    }
}

TEST_CASE("the watchdog reports what each unit waits on", "[controller][kernel]") {
    Simulator sim(50);
    auto& never = sim.add_link<int>("never_fed", LinkParams{});
    auto& fed = sim.add_link<int>("fed", LinkParams{});
    sim.add_unit<Producer>("idle_producer", never, 0);
    sim.add_unit<Consumer>("starving_consumer", never, 1);
    sim.add_unit<Producer>("busy_producer", fed, 2);
    sim.add_unit<Consumer>("busy_consumer", fed, 2);
    try {
        sim.run([&] { return all_done(sim); }, 10000);
        FAIL("the watchdog did not fire");
    } catch (const std::runtime_error& error) {
        const std::string what = error.what();
        CHECK(what.find("watchdog") != std::string::npos);
        CHECK(what.find("starving_consumer") != std::string::npos);
        CHECK(what.find("items on 'never_fed'") != std::string::npos);
        CHECK(sim.cycle() == 3 + 50);  // the last movement: the pop in cycle 2; cycles 3 .. 52 moved nothing
    }
}

TEST_CASE("two simulators in one process are independent", "[controller][kernel]") {
    auto build = [](Simulator& sim, int count, uint32_t latency) -> Consumer& {
        auto& link = sim.add_link<int>("l", LinkParams{latency, 1, 2});
        sim.add_unit<Producer>("producer", link, count);
        return sim.add_unit<Consumer>("consumer", link, count, 3);
    };
    Simulator alone;
    Consumer& alone_consumer = build(alone, 6, 2);
    alone.run([&] { return all_done(alone); }, 1000);

    Simulator a, b;
    Consumer& ca = build(a, 6, 2);
    Consumer& cb = build(b, 9, 4);
    a.start();
    b.start();
    while (!all_done(a) || !all_done(b)) {  // interleaved, cycle by cycle
        if (!all_done(a)) a.step();
        if (!all_done(b)) b.step();
        REQUIRE(a.cycle() < 1000);
    }
    CHECK(ca.pop_cycles == alone_consumer.pop_cycles);
    CHECK(a.stats().get("unit.producer.stall_cycles") == alone.stats().get("unit.producer.stall_cycles"));
    CHECK(cb.values.size() == 9);
    CHECK(a.stats().get("cycles.total") == a.cycle());
    CHECK(b.stats().get("cycles.total") == b.cycle());
    CHECK(a.cycle() != b.cycle());
}

TEST_CASE("an isolated memory access takes exactly the configured latency", "[controller][memory][timing]") {
    for (uint32_t latency : {1u, 4u, 20u}) {
        for (uint32_t link_latency : {1u, 3u}) {
            MemoryConfig config;
            config.latency_cycles = latency;
            config.bytes_per_cycle = 64;
            MemoryBench bench(config, {MemRequest{MemOp::read, 0, 48, 0}}, LinkParams{link_latency, 1, 4},
                              LinkParams{link_latency, 1, 4});
            bench.run();
            INFO("latency " << latency << ", link latency " << link_latency);
            REQUIRE(bench.client->issue_cycles == std::vector<uint64_t>{0});
            // seen by the memory at link_latency, response pushed latency cycles later, visible
            // after the response link's latency
            CHECK(bench.client->response_cycles == std::vector<uint64_t>{link_latency + latency + link_latency});
            CHECK(bench.sim.stats().get("memory.reads") == 1);
            CHECK(bench.sim.stats().get("memory.read_bytes") == 48);
        }
    }
    // A request of several beats adds one cycle per further beat.
    MemoryConfig config;
    config.latency_cycles = 10;
    config.bytes_per_cycle = 16;
    MemoryBench bench(config, {MemRequest{MemOp::write, 0, 48, 0}}, LinkParams{1, 1, 4}, LinkParams{1, 1, 4});
    bench.run();
    CHECK(bench.client->response_cycles == std::vector<uint64_t>{1 + 10 + 2 + 1});
}

TEST_CASE("a DRAM memory answers after its row's commands, overtaking across banks, within its queue depth",
          "[controller][memory][dram][timing]") {
    MemoryConfig config;
    config.kind = "dram";
    config.dram = dram_preset("hbm2");
    const DramTiming timing(config.dram, 1000.0 / config.dram.tck_ns);
    const auto& t = timing.cycles();
    const uint64_t burst = config.dram.burst_bytes, channels = config.dram.channels;
    const uint64_t bank_stride = burst * channels * (config.dram.row_bytes / burst);  // ro-ra-ba-co-ch: the next bank
    const uint64_t row_stride = bank_stride * config.dram.banks;
    // Two misses in one bank and channel (a conflict for the second), then a miss in another
    // bank: the third is answered before the second.
    MemoryBench bench(config,
                      {MemRequest{MemOp::read, 0, 16, 0}, MemRequest{MemOp::read, row_stride, 16, 1},
                       MemRequest{MemOp::read, bank_stride, 16, 2}},
                      LinkParams{1, 1, 4}, LinkParams{1, 1, 4});
    bench.run();
    REQUIRE(bench.client->issue_cycles == std::vector<uint64_t>{0, 1, 2});
    const uint64_t first = 1 + t.rcd + t.cl + t.burst;                               // taken at 1
    const uint64_t second = std::max<uint64_t>(2, 1 + t.ras) + t.rp + t.rcd + t.cl + t.burst;  // PRE after tRAS
    const uint64_t third = std::max(3 + t.rcd + t.cl, first) + t.burst;              // the channel's bus after the first
    CHECK(bench.client->response_cycles == std::vector<uint64_t>{first + 1, third + 1, second + 1});
    CHECK(bench.sim.stats().get("memory.dram.row_misses") == 2);
    CHECK(bench.sim.stats().get("memory.dram.row_conflicts") == 1);
    CHECK(bench.sim.stats().get("memory.reads") == 3);
    // A queue of one: each request waits for the one before it.
    config.dram.queue_depth = 1;
    MemoryBench one(config, {MemRequest{MemOp::read, 0, 16, 0}, MemRequest{MemOp::read, 16, 16, 1}}, LinkParams{1, 1, 4},
                    LinkParams{1, 1, 4});
    one.run();
    const uint64_t hit_taken = first;  // the response is pushed at `first`, the slot free from then
    CHECK(one.client->response_cycles == std::vector<uint64_t>{first + 1, hit_taken + t.cl + t.burst + 1});
    CHECK(one.sim.stats().get("memory.dram.row_hits") == 1);
    CHECK(one.sim.stats().get("memory.dram.queue_full_cycles") == first - 2);
}

TEST_CASE("a DRAM's traffic counters equal a brute-force count of the requests it was sent", "[controller][memory][dram]") {
    for (const char* preset : {"lpddr4-3200", "hbm2"}) {
        MemoryConfig config;
        config.kind = "dram";
        config.dram = dram_preset(preset);
        config.dram.t_refi = 1u << 30;  // no refresh: the rows stay as the requests leave them
        const DramTiming timing(config.dram, 1000.0 / config.dram.tck_ns);
        // Random reads and writes over a few rows of every bank, of 1..96 bytes at any offset.
        std::vector<MemRequest> requests;
        uint64_t state = 12345;
        const auto next = [&] { return (state = state * 6364136223846793005ull + 1442695040888963407ull) >> 33; };
        const uint64_t span = uint64_t{config.dram.row_bytes} * config.dram.channels * config.dram.banks * 3;
        for (uint32_t i = 0; i < 400; ++i) {
            requests.push_back(MemRequest{next() % 3 == 0 ? MemOp::write : MemOp::read, next() % span,
                                          static_cast<uint32_t>(1 + next() % 96), i});
        }
        MemoryBench bench(config, requests, LinkParams{1, 1, 4}, LinkParams{1, 1, 4});
        bench.run();
        // The brute force: bytes as asked, bursts as the addresses span them, each bank's open
        // row replayed in the order the requests were sent (one client, first come first served).
        uint64_t bytes[2] = {0, 0}, bursts[2] = {0, 0}, count[2] = {0, 0}, hits = 0;
        std::map<uint64_t, uint64_t> open_row;  // bank -> row
        for (const MemRequest& r : requests) {
            const int w = r.op == MemOp::write ? 1 : 0;
            bytes[w] += r.bytes;
            count[w] += 1;
            bursts[w] += (r.address % config.dram.burst_bytes + r.bytes + config.dram.burst_bytes - 1) / config.dram.burst_bytes;
            const DramTiming::Location l = timing.locate(r.address);
            const uint64_t bank = (uint64_t{l.channel} * config.dram.ranks + l.rank) * config.dram.banks + l.bank;
            const auto it = open_row.find(bank);
            hits += it != open_row.end() && it->second == l.row ? 1 : 0;
            open_row[bank] = l.row;
        }
        const StatsRegistry& s = bench.sim.stats();
        INFO(preset);
        CHECK(s.get("memory.reads") == count[0]);
        CHECK(s.get("memory.writes") == count[1]);
        CHECK(s.get("memory.read_bytes") == bytes[0]);
        CHECK(s.get("memory.write_bytes") == bytes[1]);
        CHECK(s.get("memory.client.read_bytes") == bytes[0]);
        CHECK(s.get("memory.client.write_bytes") == bytes[1]);
        CHECK(s.get("memory.dram.read_bursts") == bursts[0]);
        CHECK(s.get("memory.dram.write_bursts") == bursts[1]);
        CHECK(s.get("memory.dram.client.read_bursts") == bursts[0]);
        CHECK(s.get("memory.dram.client.write_bursts") == bursts[1]);
        CHECK(s.get("memory.dram.row_hits") == hits);
        CHECK(s.get("memory.dram.client.activates") == requests.size() - hits);
        CHECK(s.get("memory.dram.row_misses") + s.get("memory.dram.row_conflicts") == requests.size() - hits);
        CHECK(s.get("memory.dram.row_misses") == open_row.size());  // a bank's first access finds no row open
        CHECK(hits > 0);
    }
}

TEST_CASE("peak memory throughput equals the configured bandwidth", "[controller][memory][timing]") {
    for (uint32_t bytes_per_cycle : {16u, 64u}) {
        for (uint32_t beats : {1u, 2u}) {
            MemoryConfig config;
            config.banks = 4;
            config.bank_busy_cycles = 2;
            config.bank_interleave_bytes = 256;
            config.bytes_per_cycle = bytes_per_cycle;
            config.latency_cycles = 12;
            const int n = 64;
            std::vector<MemRequest> requests;
            for (int i = 0; i < n; ++i) {
                // consecutive banks: a bank is used again only every 4 requests
                requests.push_back(MemRequest{MemOp::read, static_cast<uint64_t>(i) * 256, beats * bytes_per_cycle, 0});
            }
            MemoryBench bench(config, requests, LinkParams{1, 1, 64}, LinkParams{1, 1, 64});
            bench.run();
            const auto& r = bench.client->response_cycles;
            REQUIRE(r.size() == static_cast<size_t>(n));
            const uint64_t span = r.back() - r.front();
            INFO(bytes_per_cycle << " bytes/cycle, " << beats << " beat(s) per request");
            CHECK(span == static_cast<uint64_t>(n - 1) * beats);  // one beat per cycle
            const double bytes_per_cycle_measured =
                static_cast<double>(static_cast<uint64_t>(n - 1) * beats * bytes_per_cycle) / static_cast<double>(span);
            CHECK(bytes_per_cycle_measured == Approx(bytes_per_cycle));
            CHECK(bench.sim.stats().get("memory.bank_conflict_cycles") == 0);
        }
    }
}

TEST_CASE("accesses to one bank are spaced by bank_busy_cycles and the conflicts are counted", "[controller][memory][timing]") {
    MemoryConfig config;
    config.banks = 4;
    config.bank_busy_cycles = 5;
    config.bank_interleave_bytes = 64;
    config.latency_cycles = 3;
    const int n = 10;
    std::vector<MemRequest> requests;
    for (int i = 0; i < n; ++i) requests.push_back(MemRequest{MemOp::read, static_cast<uint64_t>(i) * 4 * 64, 32, 0});
    MemoryBench bench(config, requests, LinkParams{1, 1, 64}, LinkParams{1, 1, 64});
    bench.run();
    const auto& r = bench.client->response_cycles;
    REQUIRE(r.size() == static_cast<size_t>(n));
    for (size_t i = 1; i < r.size(); ++i) CHECK(r[i] - r[i - 1] == 5);
    // each of the n - 1 later requests waits 4 cycles at the head of the link
    CHECK(bench.sim.stats().get("memory.bank_conflict_cycles") == static_cast<uint64_t>(n - 1) * 4);
}

TEST_CASE("a link's peak throughput equals its items_per_cycle", "[controller][kernel][timing]") {
    for (uint32_t bandwidth : {1u, 3u, 4u}) {
        Simulator sim;
        auto& link = sim.add_link<int>("wide", LinkParams{2, bandwidth, 64});
        sim.add_unit<BurstProducer>("producer", link, 30);
        auto& consumer = sim.add_unit<GreedyConsumer>("consumer", link, 30);
        sim.run([&] { return all_done(sim); }, 1000);
        INFO("items_per_cycle " << bandwidth);
        CHECK(consumer.per_cycle.begin()->first == 2);  // the latency
        for (const auto& [cycle, count] : consumer.per_cycle) {
            if (cycle < consumer.per_cycle.rbegin()->first) CHECK(count == static_cast<int>(bandwidth));
        }
        CHECK(consumer.per_cycle.size() == (30 + bandwidth - 1) / bandwidth);
    }
}

namespace {

// Issues one pass request at cycle 0.
class OnePass : public Unit {
public:
    OnePass(Link<PassRequest>& out, PassRequest pass) : Unit("one_pass"), out_(out), pass_(std::move(pass)) { produces(out_); }
    void tick(uint64_t) override {
        if (!sent_ && out_.can_push()) {
            out_.push(pass_);
            sent_ = true;
        }
        set_state(UnitState::idle);
    }
    std::string waiting_on() const override { return "nothing"; }
    bool done() const override { return sent_; }

private:
    Link<PassRequest>& out_;
    PassRequest pass_;
    bool sent_ = false;
};

class FragmentSink : public Unit {
public:
    FragmentSink(Link<Fragment>& in, size_t expected) : Unit("sink"), in_(in), expected_(expected) { consumes(in_); }
    void tick(uint64_t cycle) override {
        while (in_.can_pop()) {
            fragments.push_back(in_.pop());
            cycles.push_back(cycle);
        }
        set_state(UnitState::busy);
    }
    std::string waiting_on() const override { return "fragments"; }
    bool done() const override { return fragments.size() == expected_; }
    std::vector<Fragment> fragments;
    std::vector<uint64_t> cycles;

private:
    Link<Fragment>& in_;
    size_t expected_;
};

}  // namespace

TEST_CASE("tile order: a group's submissions set up first, then its fragments tile by tile, a point's samples in order",
          "[controller][timing][tile]") {
    auto renderer = hab::test::integrand_renderer([](const hab::SampleContext&) { return hab::test::grey(0.5); });
    const hab::Lattice lattice(17, 9, 2);
    struct Pass {
        const char* name;
        hab::PixelSet pixels;
        int stride;  // of the pass's target, in pixels
    };
    const std::vector<Pass> passes = {
        {"level 2 (full resolution)", hab::PixelSet::lattice_level(2), 1},
        {"level 1 (stride 2)", hab::PixelSet::lattice_level(1), 2},
        {"a pixel list", hab::PixelSet::list({{16, 8}, {0, 0}, {5, 1}, {4, 4}, {3, 3}, {9, 0}, {8, 7}}), 1},
    };
    for (const Pass& pass : passes) {
        for (const uint32_t rate : {1u, 3u}) {
            INFO(pass.name << ", rate " << rate);
            RendererPortConfig config{rate, 5};
            config.order = "tile";
            config.tile_points = 4;
            config.tile_samples = 3;  // samples 0-7: groups of 3, 3 and 2
            const size_t points = pass.pixels.whole_level ? static_cast<size_t>(lattice.points(pass.pixels.level))
                                                          : pass.pixels.pixels.size();
            Simulator sim;
            auto& requests = sim.add_link<PassRequest>("passes", LinkParams{1, 1, 2});
            auto& fragments = sim.add_link<Fragment>("fragments", LinkParams{1, rate, 64});
            sim.add_unit<OnePass>(requests, PassRequest{0, PassKind::estimation, 2, 0, 8, pass.pixels});
            sim.add_unit<RendererPort>("port", config, *renderer, lattice, requests, fragments, nullptr, false,
                                       StatsScope(sim.stats(), "renderer"));
            auto& sink = sim.add_unit<FragmentSink>(fragments, 8 * points);
            sim.run([&] { return all_done(sim); }, 100000);
            const auto& f = sink.fragments;
            REQUIRE(f.size() == 8 * points);
            // Every (point, sample) once; a point's samples in index order.
            std::map<std::pair<int, int>, std::vector<uint32_t>> per_point;
            for (const Fragment& x : f) per_point[{x.pixel.x, x.pixel.y}].push_back(x.sample);
            CHECK(per_point.size() == points);
            for (const auto& [pixel, samples] : per_point) CHECK(samples == std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 7});
            // Within a group the tiles come one after the other, never back; a group ends before the next.
            const int side = 4 * pass.stride;
            const auto group = [](uint32_t sample) { return sample / 3; };
            std::set<std::pair<uint32_t, long>> tiles_seen;
            for (size_t k = 1; k < f.size(); ++k) {
                const long tile = (f[k].pixel.y / side) * 1000 + f[k].pixel.x / side;
                const long before = (f[k - 1].pixel.y / side) * 1000 + f[k - 1].pixel.x / side;
                CHECK(group(f[k].sample) >= group(f[k - 1].sample));
                if (group(f[k].sample) == group(f[k - 1].sample) && tile != before) {
                    CHECK(tiles_seen.insert({group(f[k].sample), before}).second);  // left for good
                }
            }
            for (size_t k = 0; k + 1 < f.size(); ++k) CHECK(!f[k].last_of_pass);
            CHECK(f.back().last_of_pass);
            // Per group: its submissions' setup, then ceil(points x samples / rate) cycles.
            std::set<long> tiles;
            for (const Fragment& x : f) tiles.insert((x.pixel.y / side) * 1000 + x.pixel.x / side);
            CHECK(sim.stats().get("renderer.tiles") == 3 * tiles.size());
            CHECK(sim.stats().get("renderer.geometry_submissions") == 8);
            CHECK(sim.stats().get("renderer.setup_cycles") == 8 * 5);
            uint64_t cycles = 0;
            for (const uint64_t samples : {3u, 3u, 2u}) cycles += samples * 5 + (samples * points + rate - 1) / rate;
            CHECK(sink.cycles.back() == 1 + cycles - 1 + 1);  // seen at cycle 1; last push, plus the link's latency
        }
    }
}

TEST_CASE("the renderer port streams fragments_per_cycle after submission_setup_cycles per submission",
          "[controller][timing]") {
    auto renderer = hab::test::integrand_renderer([](const hab::SampleContext&) { return hab::test::grey(0.5); });
    const hab::Lattice lattice(17, 9, 2);  // Λ_2: 153 points
    for (uint32_t rate : {1u, 4u}) {
        for (uint32_t setup : {0u, 5u}) {
            Simulator sim;
            auto& passes = sim.add_link<PassRequest>("passes", LinkParams{1, 1, 2});
            auto& fragments = sim.add_link<Fragment>("fragments", LinkParams{1, rate, 64});
            sim.add_unit<OnePass>(passes, PassRequest{0, PassKind::estimation, 2, 0, 3, hab::PixelSet::lattice_level(2)});
            sim.add_unit<RendererPort>("port", RendererPortConfig{rate, setup}, *renderer, lattice, passes, fragments, nullptr, false,
                                    StatsScope(sim.stats(), "renderer"));
            auto& sink = sim.add_unit<FragmentSink>(fragments, 3 * 153);
            sim.run([&] { return all_done(sim); }, 100000);
            INFO("rate " << rate << ", setup " << setup);
            // the request is seen at cycle 1; per submission: setup cycles, then ceil(153 / rate)
            const uint64_t per_submission = setup + (153 + rate - 1) / rate;
            CHECK(sink.cycles.back() == 1 + 3 * per_submission - 1 + 1);  // last push, plus the link's latency
            CHECK(sim.stats().get("renderer.geometry_submissions") == 3);
            CHECK(sim.stats().get("renderer.setup_cycles") == 3 * setup);
            // sample-major: sample 0 over every pixel, then sample 1, …
            CHECK(sink.fragments[152].sample == 0);
            CHECK(sink.fragments[153].sample == 1);
            CHECK(sink.fragments.back().last_of_pass);
        }
    }
}

#include "hw_model/controller/memory_router.hpp"

#include <algorithm>
#include <stdexcept>

namespace hab::ctl {

MemoryRouter::MemoryRouter(std::string name, std::vector<AddressRange> on_chip, std::vector<Port> ports)
    : Unit(std::move(name)), on_chip_(std::move(on_chip)), ports_(std::move(ports)) {
    for (size_t i = 1; i < on_chip_.size(); ++i) {
        if (on_chip_[i].begin < on_chip_[i - 1].end) throw std::invalid_argument("memory router: on-chip ranges overlap or are unsorted");
    }
    for (const Port& p : ports_) {
        consumes(*p.from_client);
        consumes(*p.from_sram);
        consumes(*p.from_memory);
        produces(*p.to_client);
        produces(*p.to_sram);
        produces(*p.to_memory);
    }
}

bool MemoryRouter::on_chip(uint64_t address) const {
    const auto it = std::upper_bound(on_chip_.begin(), on_chip_.end(), address,
                                     [](uint64_t a, const AddressRange& r) { return a < r.end; });
    return it != on_chip_.end() && it->begin <= address;
}

void MemoryRouter::tick(uint64_t) {
    bool worked = false, stalled = false;
    for (const Port& p : ports_) {
        for (Link<MemResponse>* from : {p.from_sram, p.from_memory}) {
            while (from->can_pop()) {
                if (!p.to_client->can_push()) {
                    stalled = true;
                    break;
                }
                p.to_client->push(from->pop());
                worked = true;
            }
        }
        if (p.from_client->can_pop()) {
            Link<MemRequest>* to = on_chip(p.from_client->front().address) ? p.to_sram : p.to_memory;
            if (to->can_push()) {
                to->push(p.from_client->pop());
                worked = true;
            } else {
                stalled = true;
            }
        }
    }
    set_state(worked ? UnitState::busy : stalled ? UnitState::stalled : UnitState::idle);
}

Unit::Quiet MemoryRouter::quiet(uint64_t from) {
    // Quiet while nothing it could pass on is visible: a visible item, with room, is work now;
    // without room it waits for a pop of the link in its way (which wakes it).
    bool waiting = false;
    for (const Port& p : ports_) {
        for (const Link<MemResponse>* in : {p.from_sram, p.from_memory}) {
            if (!in->can_pop()) continue;
            if (p.to_client->can_push()) return Quiet{from, state(), false};
            waiting = true;
        }
        if (p.from_client->can_pop()) {
            const Link<MemRequest>* to = on_chip(p.from_client->front().address) ? p.to_sram : p.to_memory;
            if (to->can_push()) return Quiet{from, state(), false};
            waiting = true;
        }
    }
    return Quiet{UINT64_MAX, waiting ? UnitState::stalled : UnitState::idle, false};
}

}  // namespace hab::ctl

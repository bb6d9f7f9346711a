#pragma once
// MemoryRouter: the one memory interface of the controller's units when an on-chip level store
// exists (memory.sram): each client's requests go to the SRAM when their address lies in a
// range it holds, else to the pyramid memory (flat or DRAM); the responses of both come back
// on the client's one response link. A request crosses the router in its tick (it adds one
// link's latency each way: the client's link and the memory's); one request per client and
// cycle, in order per client (a request waits while the one before it in its link could not
// be passed on); responses: the SRAM's first.
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

struct AddressRange {
    uint64_t begin = 0;
    uint64_t end = 0;  // exclusive
};

class MemoryRouter : public Unit {
public:
    struct Port {
        std::string name;
        Link<MemRequest>* from_client;
        Link<MemResponse>* to_client;
        Link<MemRequest>* to_sram;
        Link<MemResponse>* from_sram;
        Link<MemRequest>* to_memory;
        Link<MemResponse>* from_memory;
    };
    // `on_chip`: the address ranges the SRAM holds, sorted and disjoint.
    MemoryRouter(std::string name, std::vector<AddressRange> on_chip, std::vector<Port> ports);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override { return "requests and responses"; }
    bool done() const override { return true; }  // holds nothing: everything is in its links
    Quiet quiet(uint64_t from) override;

    bool on_chip(uint64_t address) const;

private:
    std::vector<AddressRange> on_chip_;
    std::vector<Port> ports_;
};

}  // namespace hab::ctl

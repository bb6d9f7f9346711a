#pragma once
// FailsafeRequester: collects the localized points of a level from the Refiner; when they
// need samples beyond those the estimation passes drew (max(N_l, N_fail) > drawn_l), it builds
// the masked pass over them. The mask is walked as a hierarchy of tiles: the 2^m x 2^m tiles of
// the padded image, each split in four down to single pixels; a tile that holds no pending
// point is culled where it is met and costs nothing (neither walk cycles nor fragments);
// every tile that holds one costs cycles_per_tile.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"

namespace hab::ctl {

struct FailsafeConfig {
    uint32_t cycles_per_tile = 1;  // per tile of the mask hierarchy that holds a pending point
};
void declare_parameters(Parameters<FailsafeConfig>& p);

class FailsafeRequester : public Unit {
public:
    FailsafeRequester(std::string name, const FailsafeConfig& config, const Lattice& lattice,
                      std::vector<uint32_t> drawn_per_level, std::vector<uint32_t> localized_count_per_level,
                      Link<LocalizedPoint>& localized, Link<FailsafeRequest>& requests, StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return pending_.empty() && !ready_; }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

    // The walk over the tile hierarchy (public for tests): the pending pixels in tile order,
    // the tiles visited (holding a pending point) and culled.
    struct Walk {
        std::vector<Pixel> pixels;
        uint64_t visited = 0;
        uint64_t culled = 0;
    };
    static Walk walk(const Lattice& lattice, const std::vector<Pixel>& pending);

private:
    FailsafeConfig config_;
    const Lattice& lattice_;
    std::vector<uint32_t> drawn_;
    std::vector<uint32_t> localized_count_;
    Link<LocalizedPoint>& localized_;
    Link<FailsafeRequest>& requests_;

    std::vector<Pixel> pending_;
    std::optional<FailsafeRequest> ready_;
    uint64_t walk_cycles_left_ = 0;

    uint64_t& masked_passes_;
    uint64_t& masked_points_;
    uint64_t& tiles_visited_;
    uint64_t& tiles_culled_;
    uint64_t& walk_cycles_;
};

}  // namespace hab::ctl

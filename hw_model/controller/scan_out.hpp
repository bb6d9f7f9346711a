#pragma once
// ScanOut: progressive display. Frame after frame it reads L̂ of the finest completed level
// Λ_l from the pyramid (in raster order, sharing the memory with the other units) and
// interpolates it bilinearly to the W x H display at the pixel clock (pixel_clock_mhz /
// clock_mhz display pixels per core cycle). A display pixel whose lattice values have not
// arrived when it is due is an underrun (counted; the pixel waits). The first frame it
// completes on the finest level m is the final image.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "hw_model/controller/parameters.hpp"
#include "hw_model/controller/messages.hpp"
#include "hw_model/controller/pyramid_store.hpp"
#include "hw_model/controller/stats.hpp"
#include "hw_model/controller/unit.hpp"
#include "hw_model/image.hpp"

namespace hab::ctl {

struct ScanOutConfig {
    bool enabled = true;
    double pixel_clock_mhz = 148.5;
    uint32_t max_outstanding = 16;
};
void declare_parameters(Parameters<ScanOutConfig>& p);

class ScanOut : public Unit {
public:
    ScanOut(std::string name, const ScanOutConfig& config, double clock_mhz, const PyramidStore& store,
            Link<LevelDone>& level_done, Link<MemRequest>& memory_requests, Link<MemResponse>& memory_responses,
            StatsScope stats);

    void tick(uint64_t cycle) override;
    std::string waiting_on() const override;
    bool done() const override { return !config_.enabled || final_frame_done_; }
    bool free_running() const override { return true; }
    Quiet quiet(uint64_t from) override;
    void skip(uint64_t cycles) override;

    const Image& last_frame() const { return last_frame_; }
    int last_frame_level() const { return last_frame_level_; }

    // Called for every completed frame (level shown, cycle).
    std::function<void(const Image& frame, int level, uint64_t cycle)> on_frame;

private:
    Rgb display_pixel(int x, int y) const;
    // Whether the lattice values display pixel emitted_ needs have arrived.
    bool next_pixel_ready() const;
    double next_budget(double budget) const { return std::min(budget + pixels_per_cycle_, budget_cap_); }

    ScanOutConfig config_;
    double pixels_per_cycle_;
    double budget_cap_;  // max(1, pixels_per_cycle_)
    const PyramidStore& store_;
    Link<LevelDone>& level_done_;
    Link<MemRequest>& requests_;
    Link<MemResponse>& responses_;

    int finest_complete_ = -1;
    bool frame_active_ = false;
    int frame_level_ = 0;
    int stride_ = 1;       // of frame_level_
    int level_width_ = 1;  // of frame_level_
    std::vector<Pixel> points_;  // Λ_frame_level in raster order
    std::vector<Rgb> values_;
    uint32_t frame_tag_ = 0;    // tags the reads of the current frame
    size_t outstanding_ = 0;    // reads in flight, of any frame
    bool quiet_underrun_ = false;  // of the current quiet stretch: a pixel is due and waits
    size_t issued_ = 0;
    size_t received_ = 0;
    size_t emitted_ = 0;
    int emit_x_ = 0, emit_y_ = 0;  // display pixel emitted_ (raster order)
    int shift_ = 0;                // log2(stride_)
    uint64_t quiet_cycles_ = 0;    // of the current quiet stretch on the pixel clock (0: none) ...
    double quiet_budget_ = 0.0;    // ... and the budget after all of them
    double budget_ = 0.0;
    Image frame_;
    Image last_frame_;
    int last_frame_level_ = -1;
    bool final_frame_done_ = false;

    uint64_t& frames_;
    uint64_t& pixels_;
    uint64_t& underrun_cycles_;
    uint64_t& final_frame_cycle_;
    std::vector<uint64_t*> frames_per_level_;
};

}  // namespace hab::ctl

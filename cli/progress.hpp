#pragma once
// A progress line for long renders: a Renderer decorator that forwards every request to the
// real renderer and counts the samples shaded against the expected total, redrawing one line
// in place on a terminal. While drawing, it forwards a request of many samples as several
// requests over consecutive samples of the same pixels (the renderer contract makes a value
// independent of what else is in its request; a sample stays one pass), so that a long request
// still shows progress.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "hw_model/renderer.hpp"

namespace hab {

// stderr when it is a terminal, else nullptr: progress is only drawn for a person watching.
std::FILE* progress_terminal();

class ProgressRenderer : public Renderer {
public:
    // `terminal` receives the line (redrawn with '\r'); nullptr counts without drawing.
    // `expected_samples` may be an estimate (the percentage is capped at 100).
    ProgressRenderer(Renderer& inner, uint64_t expected_samples, std::string label, std::FILE* terminal);

    const SceneInfo& scene() const override { return inner_.scene(); }
    void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) override;
    // Primary passes are not light samples: forwarded, not counted.
    void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out) override {
        inner_.primary(lattice, request, out);
    }

    uint64_t shaded_samples() const { return shaded_samples_; }
    uint64_t requests() const { return requests_; }  // the passes: requests made of this renderer
    // The text of the progress line, without '\r': the share done, samples, passes, the rate
    // and the time left at that rate.
    std::string line() const;

    // Draws the final count and ends the line (when drawing at all).
    void finish();

private:
    void count_and_maybe_draw(uint64_t samples);
    void shade_in_chunks(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out);
    void draw();

    Renderer& inner_;
    uint64_t expected_samples_;
    std::string label_;
    std::FILE* terminal_;
    uint64_t shaded_samples_ = 0;
    uint64_t requests_ = 0;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();  // for the rate and time left
    std::chrono::steady_clock::time_point last_draw_{};
    bool drawn_ = false;
};

}  // namespace hab

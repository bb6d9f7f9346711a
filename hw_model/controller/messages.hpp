#pragma once
// The payloads that travel on the controller's links (the table in docs/controller.md).
#include <cstdint>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/lattice.hpp"
#include "hw_model/renderer.hpp"

namespace hab::ctl {

enum class PassKind : uint8_t { estimation, failsafe, primary };

// PassScheduler -> RendererPort: shade samples [first_sample, end_sample) of `pixels`.
struct PassRequest {
    uint32_t id = 0;
    PassKind kind = PassKind::estimation;
    int level = 0;  // estimation: the finest level the pass serves; failsafe: the level refined
    uint32_t first_sample = 0;
    uint32_t end_sample = 0;
    PixelSet pixels;
};

// RendererPort -> SampleAccumulator: one shaded sample (demodulated: D of Ls = Le + ρ·D too).
struct Fragment {
    Pixel pixel;
    uint32_t sample = 0;
    Rgb radiance;
    float depth = 0.0f;
    uint32_t pass_id = 0;
    bool last_of_pass = false;
    Rgb reflected{};
};

// RendererPort -> GeometryBuilder: one sample of a primary pass (ALGORITHM.md §9).
struct PrimaryFragment {
    Pixel pixel;
    uint32_t sample = 0;
    PrimarySample hit;
    uint32_t pass_id = 0;
    bool last_of_pass = false;
};

enum class MemOp : uint8_t { read, write };

// A client -> PyramidMemory; the response carries the tag back.
struct MemRequest {
    MemOp op = MemOp::read;
    uint64_t address = 0;
    uint32_t bytes = 0;
    uint32_t tag = 0;
};

struct MemResponse {
    MemOp op = MemOp::read;
    uint32_t tag = 0;
};

// SampleAccumulator -> PassScheduler: every sample of the pass is in the pyramid (and
// GeometryBuilder -> PassScheduler: the primary pass is in and the Z pyramid is built).
struct PassDone {
    uint32_t pass_id = 0;
};

// PassScheduler -> Refiner.
struct RefineCommand {
    int level = 0;
    bool finalize = false;  // false: decide every new point; true: write L̂ of the localized points
};

// Refiner -> FailsafeRequester: a localized point of `level`, or the end of the level.
struct LocalizedPoint {
    int level = 0;
    Pixel pixel;
    bool end_of_level = false;
};

// FailsafeRequester -> PassScheduler: the masked pass a level needs (none when no point of it
// needs samples beyond those drawn).
struct FailsafeRequest {
    int level = 0;
    bool needed = false;
    uint32_t first_sample = 0;
    uint32_t end_sample = 0;
    std::vector<Pixel> pixels;  // in tile order
};

// Refiner -> PassScheduler and Refiner -> ScanOut: every point of Λ_level has its L̂.
struct LevelDone {
    int level = 0;
};

}  // namespace hab::ctl

#include "cli/progress.hpp"

#include <unistd.h>

#include <algorithm>

#include <fmt/format.h>

namespace hab {
namespace {

// Redrawing more often than this costs time and shows nothing a person can read.
constexpr auto kRedrawInterval = std::chrono::milliseconds(100);
// Samples per forwarded request while drawing: small enough to redraw often, large enough that
// splitting costs nothing measurable.
constexpr uint64_t kChunkSamples = 1u << 16;

}  // namespace

std::FILE* progress_terminal() { return ::isatty(STDERR_FILENO) ? stderr : nullptr; }

ProgressRenderer::ProgressRenderer(Renderer& inner, uint64_t expected_samples, std::string label,
                                   std::FILE* terminal)
    : inner_(inner), expected_samples_(expected_samples), label_(std::move(label)), terminal_(terminal) {}

void ProgressRenderer::shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    ++requests_;
    if (terminal_ == nullptr || request.end_sample <= request.first_sample) {
        inner_.shade(lattice, request, out);  // an empty range: the renderer's own error
        count_and_maybe_draw(static_cast<uint64_t>(out.pixels.size()) * out.sample_count);
        return;
    }
    shade_in_chunks(lattice, request, out);
}

void ProgressRenderer::shade_in_chunks(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) {
    // Split by samples, never by pixels: a sample stays one pass over the request's pixels
    // (splitting the pixels would multiply the passes), and a pass is the smallest progress step.
    const std::vector<Pixel> pixels = resolve_pixels(lattice, request.pixels);
    const uint32_t sample_count = request.sample_count();
    const uint32_t chunk_samples =
        static_cast<uint32_t>(std::max<uint64_t>(1, kChunkSamples / std::max<size_t>(1, pixels.size())));
    if (sample_count <= chunk_samples) {
        inner_.shade(lattice, request, out);
        count_and_maybe_draw(static_cast<uint64_t>(out.pixels.size()) * out.sample_count);
        return;
    }
    ShadeRequest part = request;
    ShadeResult part_out;
    bool first_part = true;
    for (uint32_t a = request.first_sample; a < request.end_sample; a += std::min(chunk_samples, request.end_sample - a)) {
        part.first_sample = a;
        part.end_sample = a + std::min(chunk_samples, request.end_sample - a);
        inner_.shade(lattice, part, part_out);
        if (first_part) {
            // The layout of the whole request (pixel-major: entry k * sample_count + i - first).
            out.pixels = part_out.pixels;
            out.first_sample = request.first_sample;
            out.sample_count = sample_count;
            out.radiance.assign(out.pixels.size() * sample_count, Rgb{});
            out.depth.assign(out.pixels.size() * sample_count, 0.0f);
            out.reflected.assign(part_out.reflected.empty() ? 0 : out.pixels.size() * sample_count, Rgb{});
            first_part = false;
        }
        for (size_t k = 0; k < out.pixels.size(); ++k) {
            for (uint32_t i = part.first_sample; i < part.end_sample; ++i) {
                out.radiance[out.index(k, i)] = part_out.radiance[part_out.index(k, i)];
                out.depth[out.index(k, i)] = part_out.depth[part_out.index(k, i)];
                if (!out.reflected.empty()) out.reflected[out.index(k, i)] = part_out.reflected[part_out.index(k, i)];
            }
        }
        count_and_maybe_draw(static_cast<uint64_t>(out.pixels.size()) * part_out.sample_count);
    }
}

void ProgressRenderer::count_and_maybe_draw(uint64_t samples) {
    shaded_samples_ += samples;
    if (terminal_ == nullptr) return;
    const auto now = std::chrono::steady_clock::now();
    if (!drawn_ || now - last_draw_ >= kRedrawInterval) {
        last_draw_ = now;
        draw();
    }
}

std::string ProgressRenderer::line() const {
    const double percent =
        expected_samples_ == 0
            ? 100.0
            : std::min(100.0, 100.0 * static_cast<double>(shaded_samples_) / static_cast<double>(expected_samples_));
    std::string text = fmt::format("{}: {:5.1f}% ({} of ~{} samples, pass {})", label_, percent, shaded_samples_,
                                   expected_samples_, requests_);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (seconds > 0.0 && shaded_samples_ > 0) {
        const double rate = static_cast<double>(shaded_samples_) / seconds;
        text += fmt::format(", {:.3g} M samples/s", rate / 1e6);
        if (shaded_samples_ < expected_samples_) {
            text += fmt::format(", ~{:.0f} s left", static_cast<double>(expected_samples_ - shaded_samples_) / rate);
        }
    }
    return text;
}

void ProgressRenderer::draw() {
    // "\033[K" clears what a longer earlier line left to the right.
    std::fputs(fmt::format("\r{}\033[K", line()).c_str(), terminal_);
    std::fflush(terminal_);
    drawn_ = true;
}

void ProgressRenderer::finish() {
    if (terminal_ == nullptr) return;
    draw();
    std::fputc('\n', terminal_);
    std::fflush(terminal_);
}

}  // namespace hab

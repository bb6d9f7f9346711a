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
    const std::vector<Pixel> pixels = resolve_pixels(lattice, request.pixels);
    const uint32_t sample_count = request.sample_count();
    const size_t chunk_pixels = static_cast<size_t>(std::max<uint64_t>(1, kChunkSamples / sample_count));
    if (pixels.size() <= chunk_pixels) {
        inner_.shade(lattice, request, out);
        count_and_maybe_draw(static_cast<uint64_t>(out.pixels.size()) * out.sample_count);
        return;
    }
    out.pixels = pixels;
    out.first_sample = request.first_sample;
    out.sample_count = sample_count;
    out.radiance.clear();
    out.depth.clear();
    out.radiance.reserve(pixels.size() * sample_count);
    out.depth.reserve(pixels.size() * sample_count);
    ShadeRequest part = request;
    ShadeResult part_out;
    // Results are pixel-major, so consecutive pixels' results are consecutive entries.
    for (size_t begin = 0; begin < pixels.size(); begin += chunk_pixels) {
        const size_t end = std::min(pixels.size(), begin + chunk_pixels);
        part.pixels = PixelSet::list(std::vector<Pixel>(pixels.begin() + static_cast<std::ptrdiff_t>(begin),
                                                        pixels.begin() + static_cast<std::ptrdiff_t>(end)));
        inner_.shade(lattice, part, part_out);
        out.radiance.insert(out.radiance.end(), part_out.radiance.begin(), part_out.radiance.end());
        out.depth.insert(out.depth.end(), part_out.depth.begin(), part_out.depth.end());
        count_and_maybe_draw(static_cast<uint64_t>(end - begin) * sample_count);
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
    return fmt::format("{}: {:5.1f}% ({} of ~{} samples, pass {})", label_, percent, shaded_samples_,
                       expected_samples_, requests_);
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

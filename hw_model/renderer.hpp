#pragma once
// The renderer interface the whole project uses: "shade samples i..j over this set of pixels
// (a lattice level, or a list of pixels)", returning radiance (RGB float32) and depth per
// pixel and sample. The analytic CPU scenes and the Vulkan rasterizer implement it; the golden
// model, the baselines and the controller model call it.
//
// Contract: the value for (pixel, sample index, stream) does not depend on which other pixels
// or samples are in the same request. Pixel (x, y) is the view ray through (x + t_i[0], y +
// t_i[1]) of the unpadded W x H camera; padded pixels (x >= W or y >= H) are rendered by
// widening the frustum, not painted black.
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/color.hpp"
#include "hw_model/lattice.hpp"

namespace hab {

struct SceneInfo {
    std::string name;
    std::string description;
    int sample_dimensions = 2;  // d: 2 for the pixel, plus what the scene needs
    float radiance_bound = 1.0f;  // L_max of the valid-range criterion
    int default_width = 0;
    int default_height = 0;
};

// Which copy of the sample sequence a request uses (see Sampler): one shared sequence for
// every pixel (the method of dependent tests, the accumulation buffer) or a decorrelated
// sequence per pixel (the independent and adaptive baselines, masters).
enum class SampleStream { shared, per_pixel };

struct PixelSet {
    bool whole_level = false;  // true: every point of lattice level `level`
    int level = 0;
    std::vector<Pixel> pixels;  // when !whole_level

    static PixelSet lattice_level(int l) { return PixelSet{true, l, {}}; }
    static PixelSet list(std::vector<Pixel> p) { return PixelSet{false, 0, std::move(p)}; }
};

struct ShadeRequest {
    uint32_t first_sample = 0;  // i
    uint32_t end_sample = 0;    // j (exclusive): samples i, i+1, …, j-1
    PixelSet pixels;
    SampleStream stream = SampleStream::shared;

    uint32_t sample_count() const { return end_sample - first_sample; }
};

// Pixel-major results: entry (pixel k, sample i) is at k * sample_count + (i - first_sample).
struct ShadeResult {
    std::vector<Pixel> pixels;  // the pixels shaded, in request order (raster order for a level)
    uint32_t first_sample = 0;
    uint32_t sample_count = 0;
    std::vector<Rgb> radiance;
    std::vector<float> depth;

    size_t index(size_t pixel, uint32_t sample) const {
        return pixel * sample_count + (sample - first_sample);
    }
};

class Renderer {
public:
    virtual ~Renderer() = default;
    virtual const SceneInfo& scene() const = 0;
    // Shade `request` on `lattice` (which fixes W x H, the padding and the level strides).
    // Throws std::invalid_argument for a pixel outside the padded image or an empty range.
    virtual void shade(const Lattice& lattice, const ShadeRequest& request, ShadeResult& out) = 0;
};

// Resolves a PixelSet to its pixels (raster order for a whole level); shared by renderers.
std::vector<Pixel> resolve_pixels(const Lattice& lattice, const PixelSet& set);

}  // namespace hab

#pragma once
// The renderer interface the whole project uses: "shade samples i..j over this set of pixels
// (a lattice level, or a list of pixels)", returning radiance (RGB float32) and depth per
// pixel and sample, and with it the reflected light D of Ls = Le + ρ·D when asked (ALGORITHM.md
// §10); and "the primary passes of samples i..j": per pixel and sample the visible surface's
// depth, normal, object, albedo and emission, no light (§9). The analytic CPU scenes and the
// Vulkan rasterizer implement it; the golden model, the baselines and the controller model
// call it.
//
// Contract: the value for (pixel, sample index, stream) does not depend on which other pixels
// or samples are in the same request. Pixel (x, y) is the view ray through (x + t_i[0], y +
// t_i[1]) of the unpadded W x H camera; padded pixels (x >= W or y >= H) are rendered by
// widening the frustum, not painted black.
#include <array>
#include <cstdint>
#include <limits>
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
    // ALGORITHM.md §9-§10: the renderer gives primary passes (Renderer::primary) and splits its
    // shading Ls = Le + ρ·D (ShadeRequest::reflected); reflected_bound is L_max of a
    // hierarchy that runs on D.
    bool primary_passes = false;
    bool splits_shading = false;
    float reflected_bound = 1.0f;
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
    bool reflected = false;  // also return D of Ls = Le + ρ·D (ALGORITHM.md §10; needs splits_shading)

    uint32_t sample_count() const { return end_sample - first_sample; }
};

// Pixel-major results: entry (pixel k, sample i) is at k * sample_count + (i - first_sample).
struct ShadeResult {
    std::vector<Pixel> pixels;  // the pixels shaded, in request order (raster order for a level)
    uint32_t first_sample = 0;
    uint32_t sample_count = 0;
    std::vector<Rgb> radiance;
    std::vector<float> depth;
    std::vector<Rgb> reflected;  // D, when the request asked for it (else empty)

    size_t index(size_t pixel, uint32_t sample) const {
        return pixel * sample_count + (sample - first_sample);
    }
};

// Object ids of a primary hit (ALGORITHM.md §9): the scene's objects are 0, 1, …; emitters
// have ids of their own.
inline constexpr int32_t kNoObject = -1;     // the view ray hits nothing
inline constexpr int32_t kMixedObject = -2;  // an aggregate over hits of different objects

// One primary sample: what the view ray of film sample i hits, without light.
struct PrimarySample {
    float depth = std::numeric_limits<float>::infinity();  // z along the view axis; +inf: no hit
    std::array<float, 3> normal{};  // unit, on the camera's side (0 for no hit)
    int32_t object = kNoObject;
    Rgb albedo{};    // ρ: reflectance times texture (0 on an emitter and for no hit)
    Rgb emission{};  // Le towards the camera (0 for no hit)

    bool hit() const { return object != kNoObject; }
};

// Pixel-major primary samples, indexed as ShadeResult.
struct PrimaryResult {
    std::vector<Pixel> pixels;
    uint32_t first_sample = 0;
    uint32_t sample_count = 0;
    std::vector<PrimarySample> hits;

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
    // The primary samples of `request` (its stream and pixels; `reflected` is ignored): the
    // same view rays as shade() draws for those samples. Throws std::invalid_argument when the
    // scene has no primary passes (SceneInfo::primary_passes), as this default does.
    virtual void primary(const Lattice& lattice, const ShadeRequest& request, PrimaryResult& out);
};

// Throws std::invalid_argument unless `scene` gives what the request needs (D, primary passes).
void require_split_shading(const SceneInfo& scene);
void require_primary_passes(const SceneInfo& scene);

// Resolves a PixelSet to its pixels (raster order for a whole level); shared by renderers.
std::vector<Pixel> resolve_pixels(const Lattice& lattice, const PixelSet& set);

}  // namespace hab

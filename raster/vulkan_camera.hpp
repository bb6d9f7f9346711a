#pragma once
// The camera and projection math of the Vulkan passes, apart from any device (tested by
// tests/test_vulkan_camera.cpp): where a request's pixels land in a pass's target, the field
// of view, the jittered (and thin-lens sheared) projection of a pass, the lens sample's disk,
// and the faces of a light's shadow cube that can hold an occluder.
#include <cstdint>
#include <vector>

#include "hw_model/lattice.hpp"
#include "hw_model/renderer.hpp"
#include "raster/vulkan_scene.hpp"
#include "shaders/shared_layout.h"

namespace hab {

// A rectangle of a target that a pass reads back, packed at `offset` pixels into the pass's
// readback (row-major, `width` pixels a row).
struct ReadbackTile {
    uint32_t x = 0, y = 0;  // target pixels
    uint32_t width = 0, height = 0;
    size_t offset = 0;
};

// Where request pixels land in the target. The target is always a whole lattice level: target
// pixel (a, b) <-> padded pixel (a, b) * stride, over level_width x level_height. A lattice
// level renders all of it; a pixel list (any padded pixels: stride 1, i.e. level m) renders
// the region of its bounding box of the full-resolution target, with the very projection,
// viewport and per-pass constants of the whole level-m pass, the rest scissored away. So the
// rasterization (coverage, depth, the triangle seen) of a listed pixel is the whole pass's,
// and its value, computed from the pixel's own view ray (scene.frag), the same bits.
struct Target {
    int stride = 1;
    uint32_t width = 0, height = 0;            // the whole level's target
    uint32_t region_x = 0, region_y = 0;       // the rendered region (scissor, readback), target pixels
    uint32_t region_width = 0, region_height = 0;
    bool masked = false;
    // Per request pixel, its place in a pass's readback: (b - region_y) * region_width +
    // (a - region_x), or, with readback_tiles, its tile's offset plus its place in the tile.
    std::vector<uint32_t> index;
    std::vector<uint8_t> listed;  // per region pixel, when masked
    // Empty: a pass reads back the whole region. Else only these tiles (those holding listed
    // pixels, read_back_listed_tiles), packed one after the other.
    std::vector<ReadbackTile> readback_tiles;
    size_t pixels() const { return static_cast<size_t>(region_width) * region_height; }  // region pixels
    size_t readback_pixels() const {  // a pass's readback, per attachment
        if (readback_tiles.empty()) return pixels();
        const ReadbackTile& last = readback_tiles.back();
        return last.offset + static_cast<size_t>(last.width) * last.height;
    }
};

// The target of a request's pixels (`pixels`: the request's, in order) on `lattice`.
Target make_target(const Lattice& lattice, const PixelSet& set, const std::vector<Pixel>& pixels);

// A masked target read back in tiles of `tile` x `tile` pixels (clipped to the region), only
// those holding a listed pixel, in raster order of the tiles; `index` moves to the packed
// layout. An unmasked target is returned as it is. Which pixels are rendered does not change,
// so neither does any value: only how many bytes a pass copies back.
Target read_back_listed_tiles(Target target, uint32_t tile);

// tan of half the field of view along the image's x and y: fov_degrees spans the smaller axis
// (Mitsuba's fov_axis "smaller").
struct FilmTangents {
    double x = 0, y = 0;
};
FilmTangents film_tangents(const PinholeCamera& camera, int width, int height);

// clip_from_world of one pass over `target`: film offset (t0, t1) of the pass in padded pixels,
// lens point (lens_x, lens_y) along right and up in world units (0 for a pinhole).
gpu::mat4 jittered_projection(const PinholeCamera& camera, FilmTangents tan, const Lattice& lattice,
                              const Target& target, double t0, double t1, double lens_x, double lens_y);

// The faces of a light point's shadow cube that can hold an occluder of a lit point: a face
// whose whole 90-degree frustum lies on or behind the light's plane sees only points that the
// one-sided light does not illuminate (cos theta' <= 0), so it is never rendered. Bit f for face
// f (axis f / 2, +axis for even f), the mapping of shadow_face_clip in shaders/common.glsl.
uint32_t shadow_faces_in_front(const Vec3f& light_normal);

// Shirley and Chiu's concentric mapping of [0,1)^2 onto the unit disk (the lens samples).
Vec2d concentric_disk(double u, double v);

}  // namespace hab

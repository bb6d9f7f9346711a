#include "raster/vulkan_camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "raster/host_math.hpp"

namespace hab {
Target make_target(const Lattice& lattice, const PixelSet& set, const std::vector<Pixel>& pixels) {
    Target t;
    const int level = set.whole_level ? set.level : lattice.levels();
    t.stride = lattice.stride(level);
    t.width = static_cast<uint32_t>(lattice.level_width(level));
    t.height = static_cast<uint32_t>(lattice.level_height(level));
    if (set.whole_level) {
        t.region_width = t.width;
        t.region_height = t.height;
        t.index.reserve(pixels.size());
        for (const Pixel& p : pixels) {
            t.index.push_back(static_cast<uint32_t>(p.y / t.stride) * t.width + static_cast<uint32_t>(p.x / t.stride));
        }
        return t;
    }
    int x0 = pixels[0].x, x1 = pixels[0].x, y0 = pixels[0].y, y1 = pixels[0].y;
    for (const Pixel& p : pixels) {
        x0 = std::min(x0, p.x);
        x1 = std::max(x1, p.x);
        y0 = std::min(y0, p.y);
        y1 = std::max(y1, p.y);
    }
    t.region_x = static_cast<uint32_t>(x0);
    t.region_y = static_cast<uint32_t>(y0);
    t.region_width = static_cast<uint32_t>(x1 - x0 + 1);
    t.region_height = static_cast<uint32_t>(y1 - y0 + 1);
    t.listed.assign(t.pixels(), 0);
    t.index.reserve(pixels.size());
    size_t distinct = 0;
    for (const Pixel& p : pixels) {
        const uint32_t i = static_cast<uint32_t>(p.y - y0) * t.region_width + static_cast<uint32_t>(p.x - x0);
        t.index.push_back(i);
        if (t.listed[i] == 0) ++distinct;
        t.listed[i] = 1;
    }
    t.masked = distinct < t.pixels();
    return t;
}

Target read_back_listed_tiles(Target t, uint32_t tile) {
    if (!t.masked || tile == 0) return t;
    const uint32_t tiles_x = (t.region_width + tile - 1) / tile, tiles_y = (t.region_height + tile - 1) / tile;
    std::vector<uint8_t> holds(static_cast<size_t>(tiles_x) * tiles_y, 0);
    for (size_t k = 0; k < t.pixels(); ++k) {
        if (t.listed[k] == 0) continue;
        const auto x = static_cast<uint32_t>(k % t.region_width), y = static_cast<uint32_t>(k / t.region_width);
        holds[static_cast<size_t>(y / tile) * tiles_x + x / tile] = 1;
    }
    std::vector<size_t> tile_of(holds.size(), 0);  // index into readback_tiles
    size_t offset = 0;
    for (uint32_t ty = 0; ty < tiles_y; ++ty) {
        for (uint32_t tx = 0; tx < tiles_x; ++tx) {
            if (holds[static_cast<size_t>(ty) * tiles_x + tx] == 0) continue;
            ReadbackTile r;
            r.x = t.region_x + tx * tile;
            r.y = t.region_y + ty * tile;
            r.width = std::min(tile, t.region_width - tx * tile);
            r.height = std::min(tile, t.region_height - ty * tile);
            r.offset = offset;
            offset += static_cast<size_t>(r.width) * r.height;
            tile_of[static_cast<size_t>(ty) * tiles_x + tx] = t.readback_tiles.size();
            t.readback_tiles.push_back(r);
        }
    }
    for (uint32_t& i : t.index) {
        const uint32_t x = i % t.region_width, y = i / t.region_width;
        const ReadbackTile& r = t.readback_tiles[tile_of[static_cast<size_t>(y / tile) * tiles_x + x / tile]];
        const uint32_t lx = t.region_x + x - r.x, ly = t.region_y + y - r.y;
        i = static_cast<uint32_t>(r.offset + static_cast<size_t>(ly) * r.width + lx);
    }
    return t;
}

FilmTangents film_tangents(const PinholeCamera& c, int width, int height) {
    const double w = width, h = height;
    const double tan_half = std::tan(c.fov_degrees * std::numbers::pi / 360.0);
    FilmTangents t;
    // fov_axis "smaller": the field of view spans the smaller image axis.
    if (w <= h) {
        t.x = tan_half;
        t.y = tan_half * h / w;
    } else {
        t.y = tan_half;
        t.x = tan_half * w / h;
    }
    return t;
}

gpu::mat4 jittered_projection(const PinholeCamera& c, FilmTangents tan, const Lattice& lattice, const Target& target,
                              double t0, double t1, double lens_x, double lens_y) {
    // clip = (xv / tan_x, -yv / tan_y, (zv - n) f / (f - n), zv) for view coordinates
    // xv = d·right, yv = d·up, zv = d·forward, d = p - eye; then the film -> target affine map:
    // target pixel centre a + 1/2 <-> film x = a·stride + t0 (and likewise in y). It depends on
    // the level only (never on a pixel list's region), so a list pass and the whole pass agree.
    // A thin lens (lens_x, lens_y: the lens point along right and up, world units) moves the
    // eye to e' = eye + lens_x·right + lens_y·up and shears: a point at view depth zv seen from
    // e' lands where the pinhole sees it when zv = focus distance F, so the film x of view
    // coordinates (xv', zv) relative to e' is (xv' + lens_x·zv/F) / (zv·tan_x): the shear adds
    // lens_x/(F·tan_x) (times the film scale) to the zv column, like the jitter does.
    const double tan_x = tan.x, tan_y = tan.y;
    const double n = c.near_clip, f = c.far_clip;
    const double s = target.stride;
    const double W = lattice.width(), H = lattice.height();
    const double tw = target.width, th = target.height;
    const double sx = W / (s * tw), ox = W / (s * tw) + (1.0 - 2.0 * t0 / s) / tw - 1.0;
    const double sy = H / (s * th), oy = H / (s * th) + (1.0 - 2.0 * t1 / s) / th - 1.0;
    Vec3f eye = c.eye;
    double shear_x = ox, shear_y = oy;
    if (c.thin_lens()) {
        for (int k = 0; k < 3; ++k) eye[k] += lens_x * c.right[k] + lens_y * c.up[k];
        shear_x = ox + sx * lens_x / (c.focus_distance * tan_x);
        shear_y = oy - sy * lens_y / (c.focus_distance * tan_y);
    }
    // rows of clip_from_view, then composed with view_from_world.
    double rows[4][3];
    for (int k = 0; k < 3; ++k) {
        const double xv = c.right[k] / tan_x, yv = -c.up[k] / tan_y, zv = c.forward[k];
        rows[0][k] = sx * xv + shear_x * zv;
        rows[1][k] = sy * yv + shear_y * zv;
        rows[2][k] = zv * f / (f - n);
        rows[3][k] = zv;
    }
    const double ez[4] = {0, 0, -n * f / (f - n), 0};
    gpu::mat4 m{};
    for (int r = 0; r < 4; ++r) {
        const Vec3f row{rows[r][0], rows[r][1], rows[r][2]};
        const double translation = -dot(row, eye) + ez[r];
        for (int k = 0; k < 3; ++k) m.m[k * 4 + r] = static_cast<float>(rows[r][k]);
        m.m[12 + r] = static_cast<float>(translation);
    }
    return m;
}

uint32_t shadow_faces_in_front(const Vec3f& light_normal) {
    uint32_t faces = 0;
    for (int face = 0; face < HAB_SHADOW_FACES; ++face) {
        const int axis = face / 2;
        const double sign = face % 2 == 0 ? 1.0 : -1.0;
        bool in_front = false;
        for (int corner = 0; corner < 4 && !in_front; ++corner) {
            Vec3f d{};
            d[axis] = sign;
            d[(axis + 1) % 3] = (corner & 1) != 0 ? 1.0 : -1.0;
            d[(axis + 2) % 3] = (corner & 2) != 0 ? 1.0 : -1.0;
            in_front = dot(d, light_normal) > 0.0;
        }
        if (in_front) faces |= 1u << face;
    }
    return faces;
}

Vec2d concentric_disk(double u, double v) {
    const double a = 2.0 * u - 1.0, b = 2.0 * v - 1.0;
    if (a == 0.0 && b == 0.0) return {0.0, 0.0};
    double r, phi;
    if (std::abs(a) > std::abs(b)) {
        r = a;
        phi = (std::numbers::pi / 4.0) * (b / a);
    } else {
        r = b;
        phi = std::numbers::pi / 2.0 - (std::numbers::pi / 4.0) * (a / b);
    }
    return {r * std::cos(phi), r * std::sin(phi)};
}

}  // namespace hab

#include "raster/analytic_scenes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "raster/analytic_geometry.hpp"
#include "raster/function_renderer.hpp"

namespace hab {
namespace analytic {

namespace {

double max_channel(const Albedo& a) { return std::max({a[0], a[1], a[2]}); }

}  // namespace

double bounded_emission(const SceneGeometry& geometry, double bound, double margin) {
    // Per sample L <= albedo · L_e · A / (π · dz²) (see analytic_geometry.hpp), so L_e =
    // margin · bound · π / (A · max_s albedo_s / dz_s²) keeps every sample <= margin · bound.
    const double h = geometry.light.height;
    if (!(h > 0.0) || !(geometry.light.size > 0.0)) throw std::logic_error("analytic scene: degenerate light");
    double worst = geometry.max_ground_albedo / (h * h);
    for (const Box& b : geometry.boxes) {
        const double dz = h - b.z1;
        if (!(dz > 0.0) || b.z0 < 0.0 || b.z0 > b.z1) {
            throw std::logic_error("analytic scene: box '" + b.name + "' is not between the ground and the light");
        }
        worst = std::max(worst, max_channel(b.albedo) / (dz * dz));
    }
    if (!(worst > 0.0)) throw std::logic_error("analytic scene: every surface is black");
    return margin * bound * std::numbers::pi / (geometry.light.area() * worst);
}

SurfaceHit primary_hit(const SceneGeometry& geometry, double x, double y) {
    SurfaceHit hit;
    hit.point = {x, y, 0.0};
    for (size_t i = 0; i < geometry.boxes.size(); ++i) {
        const Box& b = geometry.boxes[i];
        if (b.footprint.contains(x, y) && (hit.box < 0 || b.z1 > hit.point.z)) {
            hit.point.z = b.z1;
            hit.box = static_cast<int>(i);
            hit.albedo = b.albedo;
        }
    }
    if (hit.box < 0) hit.albedo = geometry.ground_albedo(x, y);
    return hit;
}

bool occluded(const SceneGeometry& geometry, const Vec3& from, int from_box, const Vec3& to) {
    const double o[3] = {from.x, from.y, from.z};
    const double d[3] = {to.x - from.x, to.y - from.y, to.z - from.z};
    constexpr double kEps = 1e-12;  // in segment parameter: ignore touching the start point
    for (size_t i = 0; i < geometry.boxes.size(); ++i) {
        if (static_cast<int>(i) == from_box) continue;
        const Box& b = geometry.boxes[i];
        const double lo[3] = {b.footprint.x0, b.footprint.y0, b.z0};
        const double hi[3] = {b.footprint.x1, b.footprint.y1, b.z1};
        double enter = 0.0, exit = 1.0;
        bool miss = false;
        for (int a = 0; a < 3 && !miss; ++a) {
            if (d[a] == 0.0) {
                miss = o[a] < lo[a] || o[a] > hi[a];
                continue;
            }
            double ta = (lo[a] - o[a]) / d[a];
            double tb = (hi[a] - o[a]) / d[a];
            if (ta > tb) std::swap(ta, tb);
            enter = std::max(enter, ta);
            exit = std::min(exit, tb);
            miss = enter > exit;
        }
        if (!miss && exit > kEps) return true;
    }
    return false;
}

ShadedSample shade(const SceneGeometry& g, const SampleContext& ctx) {
    const FilmMap map = g.film_map(ctx.image_width, ctx.image_height);
    const SurfaceHit hit = primary_hit(g, map.ground_x(ctx.film_x), map.ground_y(ctx.film_y));
    const Vec3 q = g.light.point(static_cast<double>(ctx.t[2]), static_cast<double>(ctx.t[3]));
    ShadedSample out;
    out.depth = static_cast<float>(g.camera_height - hit.point.z);
    if (occluded(g, hit.point, hit.box, q)) return out;  // radiance stays black
    const double dx = q.x - hit.point.x, dy = q.y - hit.point.y, dz = q.z - hit.point.z;
    const double r2 = dx * dx + dy * dy + dz * dz;
    // albedo/π · L_e · cosθ cosθ' / r² · A, cosθ = cosθ' = dz / r.
    const double k = g.emission * g.light.area() * dz * dz / (std::numbers::pi * r2 * r2);
    for (int c = 0; c < kChannels; ++c) {
        out.radiance[c] = static_cast<float>(hit.albedo[static_cast<size_t>(c)] * k);
        out.reflected[c] = static_cast<float>(k);  // D: the same without the albedo
    }
    return out;
}

PrimarySample primary(const SceneGeometry& g, const SampleContext& ctx) {
    const FilmMap map = g.film_map(ctx.image_width, ctx.image_height);
    const SurfaceHit hit = primary_hit(g, map.ground_x(ctx.film_x), map.ground_y(ctx.film_y));
    PrimarySample out;
    out.depth = static_cast<float>(g.camera_height - hit.point.z);
    out.normal = {0.0f, 0.0f, 1.0f};  // every visible surface is horizontal, facing the camera above
    out.object = hit.box + 1;          // the ground is 0, box i is i + 1
    for (int c = 0; c < kChannels; ++c) out.albedo[c] = static_cast<float>(hit.albedo[static_cast<size_t>(c)]);
    return out;
}

double reflected_bound(const SceneGeometry& g) {
    // D <= L_e · A / (π · dz²) (see analytic_geometry.hpp), largest on the highest surface.
    double dz = g.light.height;
    for (const Box& b : g.boxes) dz = std::min(dz, g.light.height - b.z1);
    return g.emission * g.light.area() / (std::numbers::pi * dz * dz);
}

std::optional<PixelRect> pixels_inside(const SceneGeometry& geometry, const Rect& rect, int width, int height) {
    // Pixel x covers film [x, x + 1); both maps are increasing, so the pixel lies inside
    // [rect.x0, rect.x1) when ground_x(x) >= x0 and ground_x(x + 1) <= x1.
    const FilmMap m = geometry.film_map(width, height);
    const auto first = [](double lo, double offset, double scale) { return std::ceil((lo - offset) / scale); };
    const auto end = [](double hi, double offset, double scale) { return std::floor((hi - offset) / scale); };
    const double x0 = std::max(0.0, first(rect.x0, m.x_offset, m.x_scale));
    const double x1 = std::min(static_cast<double>(width), end(rect.x1, m.x_offset, m.x_scale));
    const double y0 = std::max(0.0, first(rect.y0, m.y_offset, m.y_scale));
    const double y1 = std::min(static_cast<double>(height), end(rect.y1, m.y_offset, m.y_scale));
    if (!(x1 > x0) || !(y1 > y0)) return std::nullopt;
    return PixelRect{static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1), static_cast<int>(y1)};
}

}  // namespace analytic

namespace {

std::optional<PixelRect> scanline_smooth(int width, int height) {
    const auto& g = analytic::scanline_geometry();
    return analytic::pixels_inside(g, g.smooth, width, height);
}

std::optional<PixelRect> softshadow_smooth(int width, int height) {
    const auto& g = analytic::softshadow_geometry();
    return analytic::pixels_inside(g, g.smooth, width, height);
}

const analytic::SceneGeometry& geometry_of(std::string_view name) {
    if (name == "scanline") return analytic::scanline_geometry();
    return analytic::softshadow_geometry();
}

SceneInfo with_split_shading(SceneInfo info, const analytic::SceneGeometry& g) {
    info.primary_passes = true;
    info.splits_shading = true;
    info.reflected_bound = static_cast<float>(analytic::reflected_bound(g));
    return info;
}

}  // namespace

const std::vector<AnalyticSceneEntry>& analytic_scenes() {
    static const std::vector<AnalyticSceneEntry> scenes = {
        {with_split_shading(SceneInfo{"scanline",
                                      "the paper's setting: a ground line seen from above under a square area light, a "
                                      "plate casting a soft shadow (umbra and penumbrae) across part of it, and an "
                                      "albedo step in a lit part",
                                      4, 1.0f, 257, 1},
                            analytic::scanline_geometry()),
         &scanline_smooth},
        {with_split_shading(SceneInfo{"softshadow",
                                      "a ground plane seen from above under a square area light: plates and a box at "
                                      "several heights casting soft shadows and seen with hard edges, a fine "
                                      "checkerboard, and a smoothly lit region",
                                      4, 1.0f, 128, 128},
                            analytic::softshadow_geometry()),
         &softshadow_smooth},
    };
    return scenes;
}

const AnalyticSceneEntry& find_analytic_scene(std::string_view name) {
    const auto& scenes = analytic_scenes();
    for (const auto& entry : scenes) {
        if (entry.info.name == name) return entry;
    }
    std::string known;
    for (const auto& entry : scenes) known += (known.empty() ? "" : ", ") + entry.info.name;
    throw std::invalid_argument("unknown scene '" + std::string(name) + "' (known: " + known + ")");
}

std::unique_ptr<Renderer> make_analytic_scene(std::string_view name, std::shared_ptr<const Sampler> sampler) {
    const AnalyticSceneEntry& entry = find_analytic_scene(name);
    const analytic::SceneGeometry& geometry = geometry_of(entry.info.name);
    return std::make_unique<FunctionRenderer>(
        entry.info, std::move(sampler), [&geometry](const SampleContext& ctx) { return analytic::shade(geometry, ctx); },
        [&geometry](const SampleContext& ctx) { return analytic::primary(geometry, ctx); });
}

}  // namespace hab

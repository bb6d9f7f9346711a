#include "cli/display_views.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "cli/png_io.hpp"

namespace hab {
namespace {

// Black → red → yellow → white, for t in [0, 1].
Rgb heat(double t) {
    t = std::clamp(t, 0.0, 1.0);
    const auto f = [&](double lo) { return static_cast<float>(std::clamp((t - lo) * 3.0, 0.0, 1.0)); };
    return Rgb{{f(0.0), f(1.0 / 3.0), f(2.0 / 3.0)}};
}

// The error view's full scale: mean absolute error over the channels, in radiance.
constexpr double kErrorFullScale = 0.1;

// The samples view: log(1 + samples) against the most any pixel took.
uint32_t most_samples(const LevelSnapshot& fine) {
    uint32_t most = 1;
    for (uint32_t n : fine.samples) most = std::max(most, n);
    return most;
}

const LevelSnapshot& finest(const PyramidSnapshot& snapshot) {
    if (snapshot.levels.empty()) throw std::invalid_argument("the pyramid has no levels");
    return snapshot.levels.back();
}

std::string fmt_percent(double percent) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f%%", percent);
    return text;
}

}  // namespace

ViewMode parse_view_mode(const std::string& name) {
    for (ViewMode m : {ViewMode::scanout, ViewMode::level, ViewMode::flags, ViewMode::samples, ViewMode::error,
                       ViewMode::geometry}) {
        if (name == to_string(m)) return m;
    }
    throw std::invalid_argument("unknown view '" + name + "' (known: scanout, level, flags, samples, error, geometry)");
}

const char* to_string(ViewMode mode) {
    switch (mode) {
        case ViewMode::scanout: return "scanout";
        case ViewMode::level: return "level";
        case ViewMode::flags: return "flags";
        case ViewMode::samples: return "samples";
        case ViewMode::error: return "error";
        case ViewMode::geometry: return "geometry";
    }
    return "?";
}

Image interpolate_level(const LevelSnapshot& level, int width, int height) {
    Image out(width, height);
    const int s = level.stride;
    auto at = [&](int a, int b) -> const Rgb& {
        return level.reconstructed[static_cast<size_t>(b) * static_cast<size_t>(level.width) + static_cast<size_t>(a)];
    };
    for (int y = 0; y < height; ++y) {
        const int b = std::min(y / s, level.height - 1), b1 = std::min(b + 1, level.height - 1);
        const float fy = static_cast<float>(y - b * s) / static_cast<float>(s);
        for (int x = 0; x < width; ++x) {
            const int a = std::min(x / s, level.width - 1), a1 = std::min(a + 1, level.width - 1);
            const float fx = static_cast<float>(x - a * s) / static_cast<float>(s);
            for (int c = 0; c < kChannels; ++c) {
                const float top = (1 - fx) * at(a, b)[c] + fx * at(a1, b)[c];
                const float bottom = (1 - fx) * at(a, b1)[c] + fx * at(a1, b1)[c];
                out.at(x, y)[c] = (1 - fy) * top + fy * bottom;
            }
        }
    }
    return out;
}

int finest_complete_level(const PyramidSnapshot& snapshot) {
    int complete = 0;
    for (const LevelSnapshot& level : snapshot.levels) {
        if (level.level == 0) continue;
        for (size_t i = 0; i < level.flags.size(); ++i) {
            const size_t a = i % static_cast<size_t>(level.width), b = i / static_cast<size_t>(level.width);
            if ((a % 2 == 1 || b % 2 == 1) && level.flags[i] == PointFlag::base) return complete;
        }
        complete = level.level;
    }
    return complete;
}

Image view_image(const PyramidSnapshot& snapshot, int width, int height, ViewMode mode, int level,
                 const std::optional<Image>& master) {
    const LevelSnapshot& fine = finest(snapshot);
    if (width > fine.width || height > fine.height) throw std::invalid_argument("the view is larger than the pyramid");
    switch (mode) {
        case ViewMode::scanout:
            return interpolate_level(snapshot.levels[static_cast<size_t>(finest_complete_level(snapshot))], width, height);
        case ViewMode::level:
            if (level < 0 || level >= static_cast<int>(snapshot.levels.size())) {
                throw std::invalid_argument("level " + std::to_string(level) + " is not a level of the pyramid (0 to " +
                                            std::to_string(snapshot.levels.size() - 1) + ")");
            }
            return interpolate_level(snapshot.levels[static_cast<size_t>(level)], width, height);
        case ViewMode::flags: {
            Image out(width, height);
            for (int y = 0; y < height; ++y) {
                for (int x = 0; x < width; ++x) {
                    const size_t i = static_cast<size_t>(y) * static_cast<size_t>(fine.width) + static_cast<size_t>(x);
                    out.at(x, y) = localization_colour(fine.flags[i], fine.reasons.empty() ? 0u : fine.reasons[i]);
                }
            }
            return out;
        }
        case ViewMode::samples: {
            // log(1 + samples) against the most any pixel took, so that one failsafe point does
            // not wash out the rest.
            const uint32_t most = most_samples(fine);
            Image out(width, height);
            for (int y = 0; y < height; ++y) {
                for (int x = 0; x < width; ++x) {
                    const uint32_t n = fine.samples[static_cast<size_t>(y) * static_cast<size_t>(fine.width) + static_cast<size_t>(x)];
                    out.at(x, y) = heat(std::log1p(n) / std::log1p(most));
                }
            }
            return out;
        }
        case ViewMode::error: {
            if (!master) throw std::invalid_argument("the error view needs a master image");
            if (master->width != width || master->height != height) {
                throw std::invalid_argument("the master is " + std::to_string(master->width) + "x" +
                                            std::to_string(master->height) + " but the image is " + std::to_string(width) +
                                            "x" + std::to_string(height));
            }
            // Mean absolute error over the channels against kErrorFullScale.
            Image out(width, height);
            for (int y = 0; y < height; ++y) {
                for (int x = 0; x < width; ++x) {
                    const Rgb& v = fine.reconstructed[static_cast<size_t>(y) * static_cast<size_t>(fine.width) + static_cast<size_t>(x)];
                    double e = 0;
                    for (int c = 0; c < kChannels; ++c) e += std::abs(v[c] - master->at(x, y)[c]) / kChannels;
                    out.at(x, y) = heat(e / kErrorFullScale);
                }
            }
            return out;
        }
        case ViewMode::geometry: {
            // Each pixel's own Z_l(p), l = level(p) (what criterion 4 read for it): a colour per
            // object, white where the support holds several, black where it holds nothing or
            // the point is of level 0; darker the wider the normal cone (90 degrees: a third).
            if (!finest(snapshot).has_z()) throw std::invalid_argument("the dump holds no Z pyramid (a run without --geometry-criterion)");
            const int m = static_cast<int>(snapshot.levels.size()) - 1;
            Image out(width, height);
            for (int y = 0; y < height; ++y) {
                for (int x = 0; x < width; ++x) {
                    const int bits = x | y;
                    const int zeros = bits == 0 ? m : std::min(m, std::countr_zero(static_cast<unsigned>(bits)));
                    const int l = m - zeros;
                    if (l == 0) continue;
                    const LevelSnapshot& at = snapshot.levels[static_cast<size_t>(l)];
                    const size_t i = static_cast<size_t>(y >> zeros) * static_cast<size_t>(at.width) + static_cast<size_t>(x >> zeros);
                    const int id = static_cast<int>(at.z_id[i]);
                    Rgb c{};
                    if (id == kMixedObject) {
                        c = Rgb{{1.0f, 1.0f, 1.0f}};
                    } else if (id >= 0) {
                        const uint32_t h = static_cast<uint32_t>(id) * 2654435761u;
                        c = Rgb{{0.25f + 0.75f * static_cast<float>(h >> 24) / 255.0f,
                                 0.25f + 0.75f * static_cast<float>((h >> 16) & 255u) / 255.0f,
                                 0.25f + 0.75f * static_cast<float>((h >> 8) & 255u) / 255.0f}};
                    }
                    const float shade = 1.0f - 0.67f * std::min(at.z_cone[i], 90.0f) / 90.0f;
                    for (int k = 0; k < kChannels; ++k) c[k] *= shade;
                    out.at(x, y) = c;
                }
            }
            return out;
        }
    }
    throw std::invalid_argument("unknown view mode");
}

ViewLegend view_legend(const PyramidSnapshot& snapshot, int width, int height, ViewMode mode) {
    const LevelSnapshot& fine = finest(snapshot);
    ViewLegend legend;
    const auto heat_scale = [&](const std::vector<double>& at, auto label_of) {
        for (double t : at) legend.entries.push_back({heat(t), label_of(t)});
    };
    switch (mode) {
        case ViewMode::scanout:
        case ViewMode::level: break;
        case ViewMode::flags: {
            legend.heading = "each pixel's flag (finest level), share of the image:";
            std::vector<size_t> count(kPointFlagCount, 0);
            size_t geometry = 0, surface_predicted = 0;
            for (int y = 0; y < height; ++y) {
                for (int x = 0; x < width; ++x) {
                    const size_t i = static_cast<size_t>(y) * static_cast<size_t>(fine.width) + static_cast<size_t>(x);
                    const PointFlag f = fine.flags[i];
                    const bool localized = f == PointFlag::local || f == PointFlag::failsafe;
                    const uint32_t reasons = fine.reasons.empty() ? 0u : fine.reasons[i];
                    if (localized && (reasons & reason_geometry) != 0) {
                        ++geometry;
                    } else if (!localized && (reasons & kSurfacePredictedMark) != 0) {
                        ++surface_predicted;
                    } else {
                        ++count[static_cast<size_t>(f)];
                    }
                }
            }
            const double pixels = std::max(1.0, static_cast<double>(width) * height);
            const auto share = [&](size_t n) { return fmt_percent(100.0 * static_cast<double>(n) / pixels); };
            for (PointFlag f : {PointFlag::hierarchical, PointFlag::local, PointFlag::failsafe, PointFlag::interpolated,
                                PointFlag::base}) {
                legend.entries.push_back({localization_colour(f), std::string(to_string(f)) + " " +
                                                                      share(count[static_cast<size_t>(f)])});
            }
            if (fine.has_z()) {
                legend.entries.push_back({localization_colour(PointFlag::local, reason_geometry),
                                          "localized by geometry " + share(geometry)});
                if (surface_predicted > 0) {
                    legend.entries.push_back({localization_colour(PointFlag::hierarchical, kSurfacePredictedMark),
                                              "predicted from its surface " + share(surface_predicted)});
                }
            }
            break;
        }
        case ViewMode::samples: {
            const uint32_t most = most_samples(fine);
            legend.heading = "shaded samples per pixel (log scale):";
            heat_scale({0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0}, [&](double t) {
                return std::to_string(static_cast<long long>(std::llround(std::expm1(t * std::log1p(most)))));
            });
            break;
        }
        case ViewMode::error: {
            legend.heading = "mean absolute error against the master:";
            heat_scale({0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0}, [](double t) {
                char text[32];
                std::snprintf(text, sizeof text, t < 1.0 ? "%.3g" : ">= %.3g", t * kErrorFullScale);
                return std::string(text);
            });
            break;
        }
        case ViewMode::geometry:
            legend.heading = "Z pyramid at each pixel's level: a colour per object, darker the wider its normal cone";
            legend.entries = {{Rgb{{1.0f, 1.0f, 1.0f}}, "several objects"}, {Rgb{{0.0f, 0.0f, 0.0f}}, "none, or level 0"}};
            break;
    }
    return legend;
}

}  // namespace hab

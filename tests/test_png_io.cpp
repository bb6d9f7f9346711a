// Quick-look PNGs, read back with stb_image (Debian's libstb), a reader nobody here wrote.
#include <catch2/catch.hpp>

#include <stb_image.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include "cli/png_io.hpp"
#include "tests/support.hpp"

namespace fs = std::filesystem;
using namespace hab;

namespace {

struct Png {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;
    const uint8_t* at(int x, int y) const { return &rgb[3 * (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x))]; }
};

Png read_png(const fs::path& path) {
    int w = 0, h = 0, channels = 0;
    std::unique_ptr<uint8_t, void (*)(void*)> data(stbi_load(path.c_str(), &w, &h, &channels, 3), stbi_image_free);
    REQUIRE(data != nullptr);
    Png png{w, h, {}};
    png.rgb.assign(data.get(), data.get() + static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
    return png;
}

fs::path scratch_dir(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("hab-test-png-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

}  // namespace

TEST_CASE("a tone-mapped PNG holds the sRGB encoding of the clamped, exposed image", "[png]") {
    const fs::path dir = scratch_dir("tonemap");
    Image image(3, 2);
    image.at(0, 0) = Rgb{{0.0f, 1.0f, 0.5f}};
    image.at(1, 0) = Rgb{{0.0031308f, 0.214f, 7.0f}};  // 7 clamps to white
    image.at(2, 0) = Rgb{{-1.0f, std::nanf(""), 0.25f}};  // negative and NaN become 0
    image.at(0, 1) = Rgb{{0.1f, 0.1f, 0.1f}};
    write_png_tonemapped((dir / "a.png").string(), image, 1.0);
    const Png png = read_png(dir / "a.png");
    REQUIRE(png.width == 3);
    REQUIRE(png.height == 2);
    auto srgb = [](double v) { return std::lround(255.0 * (v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055)); };
    CHECK(png.at(0, 0)[0] == 0);
    CHECK(png.at(0, 0)[1] == 255);
    CHECK(png.at(0, 0)[2] == srgb(0.5));
    CHECK(png.at(1, 0)[0] == srgb(0.0031308));
    CHECK(png.at(1, 0)[1] == srgb(0.214));
    CHECK(png.at(1, 0)[2] == 255);
    CHECK(png.at(2, 0)[0] == 0);
    CHECK(png.at(2, 0)[1] == 0);
    CHECK(png.at(0, 1)[0] == srgb(0.1));

    write_png_tonemapped((dir / "b.png").string(), image, 2.0);  // exposure scales before the clamp
    CHECK(read_png(dir / "b.png").at(2, 0)[2] == srgb(0.5));
    fs::remove_all(dir);
}

TEST_CASE("the localization map shows each point's flag in the paper's colours", "[png]") {
    const fs::path dir = scratch_dir("flags");
    auto renderer = test::integrand_renderer([](const SampleContext& s) {
        const double u = s.film_x / s.image_width;
        return test::grey(u > 0.5 ? 0.5 : (s.sample_index % 2 ? 0.9 : 0.05));  // high contrast on the left
    });
    const Lattice lat(40, 24, 3);
    HierarchicalParams p;
    p.levels = 3;
    p.spp = 1.5;  // the finest level interpolates, the edge localizes: every flag appears
    p.n_fail = 6;
    const Reconstruction r = reconstruct_hierarchical<double>(*renderer, lat, p);
    write_localization_png((dir / "map.png").string(), r);
    const Png png = read_png(dir / "map.png");
    REQUIRE(png.width == 40);
    REQUIRE(png.height == 24);
    std::array<int, kPointFlagCount> seen{};
    for (int y = 0; y < 24; ++y) {
        for (int x = 0; x < 40; ++x) {
            const PointFlag flag = r.flags[lat.padded_index({x, y})];
            const Rgb colour = localization_colour(flag);
            ++seen[static_cast<size_t>(flag)];
            for (int c = 0; c < 3; ++c) CHECK(png.at(x, y)[c] == std::lround(255.0f * colour[c]));
        }
    }
    CHECK(seen[static_cast<size_t>(PointFlag::base)] > 0);
    CHECK(seen[static_cast<size_t>(PointFlag::failsafe)] + seen[static_cast<size_t>(PointFlag::local)] > 0);
    CHECK(seen[static_cast<size_t>(PointFlag::interpolated)] + seen[static_cast<size_t>(PointFlag::hierarchical)] > 0);
    CHECK(localization_colour(PointFlag::hierarchical)[1] > localization_colour(PointFlag::hierarchical)[0]);  // green
    CHECK(localization_colour(PointFlag::failsafe)[0] > localization_colour(PointFlag::failsafe)[1]);          // red
    fs::remove_all(dir);
}

TEST_CASE("a PNG that cannot be written names the path and leaves nothing", "[png]") {
    const fs::path dir = scratch_dir("fail");
    const std::string path = (dir / "missing" / "a.png").string();
    CHECK_THROWS_WITH(write_png_tonemapped(path, Image(2, 2)), Catch::Contains(path));
    CHECK(fs::is_empty(dir));
    fs::remove_all(dir);
}

// Per-level dumps: written from the golden model, read back by our reader, by OpenEXR's own
// tools (exrinfo, exrheader) and checked against the reconstruction they came from.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>

#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"
#include "raster/analytic_scenes.hpp"

namespace fs = std::filesystem;
using namespace hab;

namespace {

fs::path scratch_dir(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("hab-test-dump-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

Reconstruction softshadow(int w, int h, int m, bool geometry = false, bool demodulate = false) {
    const auto& entry = find_analytic_scene("softshadow");
    auto renderer = make_analytic_scene("softshadow", make_sampler(SamplerKind::sobol, 3, entry.info.sample_dimensions));
    HierarchicalParams p;
    p.levels = m;
    p.spp = 4;
    p.n_fail = 4;
    p.geometry_criterion = geometry;
    p.demodulate = demodulate;
    if (demodulate) p.radiance_bound = entry.info.reflected_bound;
    return reconstruct_hierarchical<double>(*renderer, Lattice(w, h, m), p);
}

std::string run_tool(const std::string& command) {
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
    REQUIRE(pipe != nullptr);
    std::string out;
    char buffer[4096];
    while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe.get())) out.append(buffer, n);
    return out;
}

}  // namespace

TEST_CASE("a snapshot holds every lattice point of every level, consistent with the reconstruction", "[dump]") {
    const Reconstruction r = softshadow(45, 30, 3);
    const PyramidSnapshot s = snapshot_of(r);
    REQUIRE(s.levels.size() == 4);
    uint64_t own_samples = 0;
    for (const LevelSnapshot& level : s.levels) {
        REQUIRE(level.reconstructed.size() == static_cast<size_t>(r.lattice.points(level.level)));
        CHECK(level.n == r.n_per_level[static_cast<size_t>(level.level)]);
        for (size_t i = 0; i < level.reconstructed.size(); ++i) {
            const int x = static_cast<int>(i % static_cast<size_t>(level.width)) * level.stride;
            const int y = static_cast<int>(i / static_cast<size_t>(level.width)) * level.stride;
            CHECK(level.reconstructed[i] == r.padded.at(x, y));
            if (r.lattice.level_of({x, y}) == level.level) own_samples += level.samples[i];
            for (int c = 0; c < kChannels; ++c) {
                CHECK(level.min[i][c] <= level.estimate[i][c]);
                CHECK(level.estimate[i][c] <= level.max[i][c]);
            }
        }
    }
    CHECK(own_samples == r.shaded_samples);
}

TEST_CASE("a level dump reads back exactly", "[dump]") {
    const fs::path dir = scratch_dir("roundtrip");
    PyramidSnapshot s = snapshot_of(softshadow(33, 20, 2));
    s.pass = 17;
    s.attributes = {{"scene", "softshadow"}, {"seed", "3"}};
    const std::string path = (dir / "d.exr").string();
    write_level_dump(path, s);
    const PyramidSnapshot back = read_level_dump(path);
    CHECK(back.padded_width == s.padded_width);
    CHECK(back.padded_height == s.padded_height);
    CHECK(back.pass == 17);
    CHECK(back.attributes == s.attributes);
    REQUIRE(back.levels.size() == s.levels.size());
    for (size_t l = 0; l < s.levels.size(); ++l) {
        const LevelSnapshot &a = s.levels[l], &b = back.levels[l];
        CHECK(b.level == a.level);
        CHECK(b.stride == a.stride);
        CHECK(b.width == a.width);
        CHECK(b.height == a.height);
        CHECK(b.n == a.n);
        CHECK(b.reconstructed == a.reconstructed);
        CHECK(b.estimate == a.estimate);
        CHECK(b.min == a.min);
        CHECK(b.max == a.max);
        CHECK(b.corrector == a.corrector);
        CHECK(b.samples == a.samples);
        CHECK(b.flags == a.flags);
    }
    fs::remove_all(dir);
}

TEST_CASE("with the geometry criterion and demodulation a dump holds D, the Z pyramid and the reasons, and reads back",
          "[dump][geometry]") {
    const Reconstruction r = softshadow(41, 27, 3, true, true);
    const PyramidSnapshot s = snapshot_of(r);
    for (const LevelSnapshot& level : s.levels) {
        REQUIRE(level.reflected.size() == level.reconstructed.size());
        REQUIRE(level.has_z());
        for (size_t i = 0; i < level.reconstructed.size(); ++i) {
            const Pixel p{static_cast<int>(i % static_cast<size_t>(level.width)) * level.stride,
                          static_cast<int>(i / static_cast<size_t>(level.width)) * level.stride};
            CHECK(level.reflected[i] == r.reflected.at(p.x, p.y));
            CHECK(level.reasons[i] == r.reasons[r.lattice.padded_index(p)]);
            if (level.level >= 1 && r.lattice.level_of(p) == level.level) {
                const ZAggregate& z = r.z_pyramid.at(r.lattice, p, level.level);
                CHECK(level.z_id[i] == static_cast<float>(z.id));
                CHECK(level.z_min[i] == Approx(1.0 / z.izmax));  // softshadow hits everywhere: finite depths
                CHECK(level.z_max[i] >= level.z_min[i]);
                CHECK(level.z_cone[i] >= 0.0f);
            }
        }
    }
    const fs::path dir = scratch_dir("geometry");
    const std::string path = (dir / "d.exr").string();
    write_level_dump(path, s);
    const PyramidSnapshot back = read_level_dump(path);
    REQUIRE(back.levels.size() == s.levels.size());
    for (size_t l = 0; l < s.levels.size(); ++l) {
        CHECK(back.levels[l].reflected == s.levels[l].reflected);
        CHECK(back.levels[l].reasons == s.levels[l].reasons);
        CHECK(back.levels[l].z_min == s.levels[l].z_min);
        CHECK(back.levels[l].z_max == s.levels[l].z_max);
        CHECK(back.levels[l].z_id == s.levels[l].z_id);
        CHECK(back.levels[l].z_cone == s.levels[l].z_cone);
    }
    // Without the switches a dump holds none of them (the old layout).
    const PyramidSnapshot plain = snapshot_of(softshadow(41, 27, 3));
    CHECK(plain.levels.back().reflected.empty());
    CHECK_FALSE(plain.levels.back().has_z());
    fs::remove_all(dir);
}

TEST_CASE("OpenEXR's own tools read a dump: one part per level, shared display window", "[dump]") {
    const fs::path dir = scratch_dir("tools");
    const PyramidSnapshot s = snapshot_of(softshadow(40, 24, 3));
    const std::string path = (dir / "d.exr").string();
    write_level_dump(path, s);
    const std::string info = run_tool("exrinfo -v '" + path + "' 2>&1");
    for (const LevelSnapshot& level : s.levels) {
        INFO(info);
        CHECK_THAT(info, Catch::Contains("level" + std::to_string(level.level)));
        CHECK_THAT(info, Catch::Contains(std::to_string(level.width) + " x " + std::to_string(level.height)));
    }
    CHECK_THAT(info, Catch::Contains("displayWindow: box2i [ 0, 0 - 40 24 ] 41 x 25"));
    const std::string header = run_tool("exrheader '" + path + "' 2>&1");
    CHECK_THAT(header, Catch::Contains("hab.N_l"));
    CHECK_THAT(header, Catch::Contains("\"level3\""));
    fs::remove_all(dir);
}

TEST_CASE("reading something that is not a level dump names the file", "[dump]") {
    const fs::path dir = scratch_dir("bad");
    const std::string plain = (dir / "plain.exr").string();
    write_exr(plain, Image(4, 4));
    CHECK_THROWS_WITH(read_level_dump(plain), Catch::Contains(plain) && Catch::Contains("hab.level"));
    CHECK_THROWS_WITH(read_level_dump((dir / "none.exr").string()), Catch::Contains("does not exist"));
    const fs::path text = dir / "text.exr";
    std::FILE* f = std::fopen(text.c_str(), "w");
    std::fputs("not an image", f);
    std::fclose(f);
    CHECK_THROWS_WITH(read_level_dump(text.string()), Catch::Contains("not an OpenEXR file"));
    fs::remove_all(dir);
}

TEST_CASE("a dump whose numbers are not numbers is refused with the file and the attribute named", "[dump]") {
    const fs::path dir = scratch_dir("numbers");
    const PyramidSnapshot good = snapshot_of(softshadow(9, 9, 1));
    // hab.width and hab.height are free attributes of the snapshot; the rest are the writer's
    // own, so each bad value goes in through the attributes that shadow nothing.
    for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
             {"width", "abc"}, {"width", "3abc"}, {"height", ""}, {"height", "-2"}, {"width", "0"},
             {"height", "99999999999999999999999"}}) {
        PyramidSnapshot s = good;
        s.attributes = {{key, value}};
        const std::string path = (dir / ("bad-" + key + ".exr")).string();
        write_level_dump(path, s);
        CHECK_THROWS_WITH(read_level_dump(path), Catch::Contains(path) && Catch::Contains("hab." + key) &&
                                                     Catch::Contains("not a whole number"));
    }
    PyramidSnapshot s = good;
    s.attributes = {{"width", "9"}, {"height", "9"}};
    const std::string path = (dir / "fine.exr").string();
    write_level_dump(path, s);
    CHECK(dump_image_size(read_level_dump(path)) == std::pair<int, int>{9, 9});
    fs::remove_all(dir);
}

// cli/exr_io: OpenEXR round trips, attributes, atomic writes and the errors that name the file.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <Imath/half.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "cli/exr_io.hpp"

namespace fs = std::filesystem;
using hab::Image;
using hab::Rgb;

namespace {

// A fresh directory per test, removed afterwards.
struct TempDir {
    fs::path path;
    TempDir() {
        std::string pattern = (fs::temp_directory_path() / "hab-exr-io-XXXXXX").string();
        REQUIRE(::mkdtemp(pattern.data()) != nullptr);
        path = pattern;
    }
    ~TempDir() {
        std::error_code ignored;
        fs::permissions(path, fs::perms::owner_all, fs::perm_options::add, ignored);
        fs::remove_all(path, ignored);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    std::vector<std::string> entries() const {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(path)) names.push_back(entry.path().filename().string());
        return names;
    }
};

uint32_t bits(float value) {
    uint32_t b = 0;
    std::memcpy(&b, &value, sizeof b);
    return b;
}

Image test_image(int width, int height) {
    const float special[] = {0.0f,
                             -0.0f,
                             std::numeric_limits<float>::denorm_min(),
                             std::numeric_limits<float>::min(),
                             1e-30f,
                             -1e-30f,
                             0.1f,
                             -3.5f,
                             1.0f / 3.0f,
                             65504.0f,
                             1e30f,
                             std::numeric_limits<float>::max(),
                             -std::numeric_limits<float>::max(),
                             std::numeric_limits<float>::infinity()};
    constexpr size_t kSpecialCount = sizeof special / sizeof special[0];
    Image image(width, height);
    size_t n = 0;
    for (Rgb& pixel : image.pixels) {
        for (int c = 0; c < hab::kChannels; ++c) pixel[c] = special[n++ % kSpecialCount];
    }
    return image;
}

void write_y_only_exr(const std::string& path) {
    Imf::Header header(2, 2);
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    std::vector<float> y(4, 0.5f);
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer frame_buffer;
    frame_buffer.insert("Y", Imf::Slice::Make(Imf::FLOAT, y.data(), header.dataWindow()));
    file.setFrameBuffer(frame_buffer);
    file.writePixels(2);
}

bool running_as_root() { return ::geteuid() == 0; }

}  // namespace

TEST_CASE("write_exr then read_exr is bit-exact for float values, tiny, huge and negative ones too") {
    TempDir dir;
    const std::string path = dir.file("round.exr");
    const Image image = test_image(7, 5);
    hab::write_exr(path, image);
    const Image back = hab::read_exr(path);
    REQUIRE(back.width == 7);
    REQUIRE(back.height == 5);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
        for (int c = 0; c < hab::kChannels; ++c) {
            INFO("pixel " << i << " channel " << c << ": wrote " << image.pixels[i][c] << " read " << back.pixels[i][c]);
            REQUIRE(bits(back.pixels[i][c]) == bits(image.pixels[i][c]));
        }
    }
    CHECK(dir.entries() == std::vector<std::string>{"round.exr"});
}

TEST_CASE("a one-pixel-high image round-trips") {
    TempDir dir;
    const std::string path = dir.file("line.exr");
    const Image image = test_image(257, 1);
    hab::write_exr(path, image);
    CHECK(hab::read_exr(path) == image);
}

TEST_CASE("write_exr writes scanline float32 R, G, B with ZIP compression and hab.* string attributes") {
    TempDir dir;
    const std::string path = dir.file("attributes.exr");
    const hab::ExrAttributes attributes = {{"scene", "softshadow"}, {"spp_requested", "2.5"}, {"empty", ""}};
    hab::write_exr(path, test_image(3, 2), attributes);

    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    CHECK(header.compression() == Imf::ZIP_COMPRESSION);
    CHECK_FALSE(header.hasTileDescription());
    std::vector<std::string> channels;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        channels.emplace_back(it.name());
        CHECK(it.channel().type == Imf::FLOAT);
    }
    CHECK(channels == std::vector<std::string>{"B", "G", "R"});  // the header keeps them sorted
    for (const auto& [key, value] : attributes) {
        const auto* attribute = header.findTypedAttribute<Imf::StringAttribute>(("hab." + key).c_str());
        REQUIRE(attribute != nullptr);
        CHECK(attribute->value() == value);
    }

    hab::ExrAttributes read_back = hab::read_exr_attributes(path);
    std::sort(read_back.begin(), read_back.end());
    hab::ExrAttributes expected = attributes;
    std::sort(expected.begin(), expected.end());
    CHECK(read_back == expected);
}

TEST_CASE("write_exr replaces an existing file") {
    TempDir dir;
    const std::string path = dir.file("again.exr");
    hab::write_exr(path, test_image(4, 4));
    Image second(2, 3);
    for (Rgb& pixel : second.pixels) pixel = Rgb::splat(0.25f);
    hab::write_exr(path, second);
    CHECK(hab::read_exr(path) == second);
    CHECK(dir.entries() == std::vector<std::string>{"again.exr"});
}

TEST_CASE("a failed write throws naming the path and leaves no file behind") {
    TempDir dir;
    SECTION("the directory does not exist") {
        const std::string path = dir.file("missing/out.exr");
        REQUIRE_THROWS_WITH(hab::write_exr(path, test_image(2, 2)), Catch::Contains(path));
        CHECK(dir.entries().empty());
    }
    SECTION("the path is a directory: the temporary file is removed when the rename fails") {
        fs::create_directory(dir.path / "taken.exr");
        const std::string path = dir.file("taken.exr");
        REQUIRE_THROWS_WITH(hab::write_exr(path, test_image(2, 2)), Catch::Contains(path));
        CHECK(dir.entries() == std::vector<std::string>{"taken.exr"});
        CHECK(fs::is_empty(dir.path / "taken.exr"));
    }
    SECTION("the image is empty") {
        const std::string path = dir.file("empty.exr");
        REQUIRE_THROWS_WITH(hab::write_exr(path, Image()), Catch::Contains(path));
        CHECK(dir.entries().empty());
    }
}

TEST_CASE("read_exr of a missing, non-EXR or non-RGB file throws naming it") {
    TempDir dir;
    SECTION("missing") {
        const std::string path = dir.file("nothing.exr");
        REQUIRE_THROWS_WITH(hab::read_exr(path), Catch::Contains(path) && Catch::Contains("does not exist"));
    }
    SECTION("not an OpenEXR file") {
        const std::string path = dir.file("text.exr");
        std::ofstream(path) << "this is not an image\n";
        REQUIRE_THROWS_WITH(hab::read_exr(path), Catch::Contains(path) && Catch::Contains("not an OpenEXR file"));
    }
    SECTION("truncated") {
        const std::string path = dir.file("cut.exr");
        hab::write_exr(path, test_image(64, 64));
        fs::resize_file(path, fs::file_size(path) / 2);
        REQUIRE_THROWS_WITH(hab::read_exr(path), Catch::Contains(path));
    }
    SECTION("a directory") {
        REQUIRE_THROWS_WITH(hab::read_exr(dir.path.string()), Catch::Contains(dir.path.string()));
    }
    SECTION("no R, G, B channels") {
        const std::string path = dir.file("luminance.exr");
        write_y_only_exr(path);
        REQUIRE_THROWS_WITH(hab::read_exr(path), Catch::Contains(path) && Catch::Contains("no R channel"));
    }
}

TEST_CASE("read_exr converts half channels and honours a data window away from the origin") {
    TempDir dir;
    const std::string path = dir.file("half.exr");
    const Imath::Box2i window(Imath::V2i(10, 20), Imath::V2i(12, 21));  // 3 x 2
    Imf::Header header(window, window);
    for (const char* name : {"R", "G", "B"}) header.channels().insert(name, Imf::Channel(Imf::HALF));
    std::vector<half> values(6 * 3);
    for (size_t i = 0; i < values.size(); ++i) values[i] = half(static_cast<float>(i) * 0.5f);
    {
        Imf::OutputFile file(path.c_str(), header);
        Imf::FrameBuffer frame_buffer;
        const char* names[] = {"R", "G", "B"};
        for (size_t c = 0; c < 3; ++c) {
            frame_buffer.insert(names[c], Imf::Slice::Make(Imf::HALF, values.data() + c, window, 3 * sizeof(half)));
        }
        file.setFrameBuffer(frame_buffer);
        file.writePixels(2);
    }
    const Image image = hab::read_exr(path);
    REQUIRE(image.width == 3);
    REQUIRE(image.height == 2);
    for (int y = 0; y < 2; ++y) {
        for (int x = 0; x < 3; ++x) {
            for (int c = 0; c < 3; ++c) {
                CHECK(image.at(x, y)[c] == static_cast<float>((y * 3 + x) * 3 + c) * 0.5f);
            }
        }
    }
}

TEST_CASE("check_output_path accepts a writable directory and leaves nothing there") {
    TempDir dir;
    hab::check_output_path(dir.file("ok.exr"));
    CHECK(dir.entries().empty());
    hab::write_exr(dir.file("existing.exr"), test_image(1, 1));
    hab::check_output_path(dir.file("existing.exr"));  // replacing a file is fine
    CHECK(dir.entries() == std::vector<std::string>{"existing.exr"});
}

TEST_CASE("check_output_path fails fast with a message naming the path") {
    TempDir dir;
    SECTION("directory does not exist") {
        const std::string path = dir.file("no/such/dir/out.exr");
        REQUIRE_THROWS_WITH(hab::check_output_path(path), Catch::Contains(path) && Catch::Contains("does not exist"));
    }
    SECTION("path is a directory") {
        REQUIRE_THROWS_WITH(hab::check_output_path(dir.path.string()), Catch::Contains("is a directory"));
    }
    SECTION("the parent is a file") {
        std::ofstream(dir.file("plain")) << "x";
        const std::string path = dir.file("plain/out.exr");
        REQUIRE_THROWS_WITH(hab::check_output_path(path), Catch::Contains("is not a directory"));
    }
    SECTION("empty path") { REQUIRE_THROWS_WITH(hab::check_output_path(""), Catch::Contains("empty")); }
    SECTION("directory not writable") {
        // Root writes into a mode-0555 directory; /sys refuses new files to everyone.
        std::string directory = dir.file("read-only");
        if (running_as_root()) {
            directory = "/sys";
        } else {
            fs::create_directory(directory);
            fs::permissions(directory, fs::perms::owner_read | fs::perms::owner_exec);
        }
        const std::string path = directory + "/out.exr";
        REQUIRE_THROWS_WITH(hab::check_output_path(path), Catch::Contains(path) && Catch::Contains("cannot create"));
        CHECK_FALSE(fs::exists(hab::temporary_path_for(path)));
    }
}

TEST_CASE("the temporary file sits beside the output and names the process") {
    CHECK(hab::temporary_path_for("/a/b/c.exr") == "/a/b/c.exr.tmp-" + std::to_string(::getpid()));
}

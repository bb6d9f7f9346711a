#include "cli/level_dump.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTestFile.h>

#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>

#include "cli/exr_io.hpp"
#include "cli/interrupt.hpp"

namespace hab {
namespace {

namespace fs = std::filesystem;

// The RGB channel groups of a part, and where they live in a LevelSnapshot.
struct RgbChannels {
    const char* prefix;
    std::vector<Rgb> LevelSnapshot::*field;
};
const RgbChannels kRgbChannels[] = {
    {"L", &LevelSnapshot::reconstructed}, {"E", &LevelSnapshot::estimate}, {"min", &LevelSnapshot::min},
    {"max", &LevelSnapshot::max},         {"corrector", &LevelSnapshot::corrector},
};
const char* const kColour[] = {"R", "G", "B"};

// The optional groups (ALGORITHM.md §9-§10): present in a part when the run had them.
const RgbChannels kReflected{"D", &LevelSnapshot::reflected};
struct ScalarChannel {
    const char* name;
    std::vector<float> LevelSnapshot::*field;
};
const ScalarChannel kZChannels[] = {
    {"Z.min", &LevelSnapshot::z_min}, {"Z.max", &LevelSnapshot::z_max}, {"Z.id", &LevelSnapshot::z_id},
    {"Z.cone", &LevelSnapshot::z_cone},
};

std::string channel(const char* prefix, int c) { return std::string(prefix) + "." + kColour[c]; }

std::string attribute(const Imf::Header& header, const std::string& name, const std::string& path) {
    const auto* a = header.findTypedAttribute<Imf::StringAttribute>(name);
    if (a == nullptr) throw std::runtime_error("'" + path + "' is not a hab level dump: a part lacks " + name);
    return a->value();
}

// A dump's numbers are decimal text attributes: digits only (a leading '-' where allowed), in
// [low, high]. std::stoi would take "3abc" as 3 and throw std::invalid_argument on "abc".
long long whole_number(const std::string& text, const std::string& name, long long low, long long high) {
    const size_t digits = !text.empty() && text[0] == '-' && low < 0 ? 1 : 0;
    const bool well_formed = text.size() > digits && text.size() - digits <= 18 &&
                             text.find_first_not_of("0123456789", digits) == std::string::npos;
    const long long value = well_formed ? std::stoll(text) : 0;
    if (!well_formed || value < low || value > high) {
        throw std::runtime_error(name + " is '" + text + "', not a whole number in [" + std::to_string(low) + ", " +
                                 std::to_string(high) + "]");
    }
    return value;
}

constexpr long long kIntMax = std::numeric_limits<int>::max();

}  // namespace

void write_level_dump(const std::string& path, const PyramidSnapshot& snapshot) {
    const std::string temporary = temporary_path_for(path);
    const PendingTemporaryFile pending(temporary);
    try {
        std::vector<Imf::Header> headers;
        for (const LevelSnapshot& level : snapshot.levels) {
            Imf::Header h(Imath::Box2i({0, 0}, {snapshot.padded_width - 1, snapshot.padded_height - 1}),
                          Imath::Box2i({0, 0}, {level.width - 1, level.height - 1}));
            h.setName("level" + std::to_string(level.level));
            h.setType(Imf::SCANLINEIMAGE);
            h.compression() = Imf::ZIP_COMPRESSION;
            for (const RgbChannels& group : kRgbChannels) {
                for (int c = 0; c < kChannels; ++c) h.channels().insert(channel(group.prefix, c), Imf::Channel(Imf::FLOAT));
            }
            h.channels().insert("samples", Imf::Channel(Imf::UINT));
            h.channels().insert("flag", Imf::Channel(Imf::UINT));
            if (!level.reflected.empty()) {
                for (int c = 0; c < kChannels; ++c) h.channels().insert(channel(kReflected.prefix, c), Imf::Channel(Imf::FLOAT));
            }
            if (level.has_z()) {
                for (const ScalarChannel& z : kZChannels) h.channels().insert(z.name, Imf::Channel(Imf::FLOAT));
                h.channels().insert("reasons", Imf::Channel(Imf::UINT));
            }
            h.insert("hab.level", Imf::StringAttribute(std::to_string(level.level)));
            h.insert("hab.stride", Imf::StringAttribute(std::to_string(level.stride)));
            h.insert("hab.N_l", Imf::StringAttribute(std::to_string(level.n)));
            h.insert("hab.pass", Imf::StringAttribute(snapshot.pass < 0 ? "end" : std::to_string(snapshot.pass)));
            for (const auto& [key, value] : snapshot.attributes) h.insert("hab." + key, Imf::StringAttribute(value));
            headers.push_back(h);
        }
        std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
        {
            Imf::StdOFStream os(stream, temporary.c_str());
            Imf::MultiPartOutputFile file(os, headers.data(), static_cast<int>(headers.size()));
            for (size_t part = 0; part < snapshot.levels.size(); ++part) {
                const LevelSnapshot& level = snapshot.levels[part];
                std::vector<uint32_t> flags;
                for (PointFlag f : level.flags) flags.push_back(static_cast<uint32_t>(f));
                Imf::FrameBuffer fb;
                const size_t pixel = sizeof(Rgb), row = pixel * static_cast<size_t>(level.width);
                for (const RgbChannels& group : kRgbChannels) {
                    const std::vector<Rgb>& values = level.*group.field;
                    for (int c = 0; c < kChannels; ++c) {
                        fb.insert(channel(group.prefix, c),
                                  Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(values.data())) +
                                                             sizeof(float) * static_cast<size_t>(c),
                                             pixel, row));
                    }
                }
                const size_t urow = sizeof(uint32_t) * static_cast<size_t>(level.width);
                fb.insert("samples", Imf::Slice(Imf::UINT, const_cast<char*>(reinterpret_cast<const char*>(level.samples.data())),
                                                sizeof(uint32_t), urow));
                fb.insert("flag", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(flags.data()), sizeof(uint32_t), urow));
                if (!level.reflected.empty()) {
                    for (int c = 0; c < kChannels; ++c) {
                        fb.insert(channel(kReflected.prefix, c),
                                  Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(level.reflected.data())) +
                                                             sizeof(float) * static_cast<size_t>(c),
                                             pixel, row));
                    }
                }
                if (level.has_z()) {
                    const size_t frow = sizeof(float) * static_cast<size_t>(level.width);
                    for (const ScalarChannel& z : kZChannels) {
                        fb.insert(z.name, Imf::Slice(Imf::FLOAT,
                                                     const_cast<char*>(reinterpret_cast<const char*>((level.*z.field).data())),
                                                     sizeof(float), frow));
                    }
                    fb.insert("reasons", Imf::Slice(Imf::UINT,
                                                    const_cast<char*>(reinterpret_cast<const char*>(level.reasons.data())),
                                                    sizeof(uint32_t), urow));
                }
                Imf::OutputPart out(file, static_cast<int>(part));
                out.setFrameBuffer(fb);
                out.writePixels(level.height);
            }
        }  // the offset tables are written here
        close_checked(stream, temporary);
        fs::rename(temporary, path);
    } catch (const std::exception& error) {
        std::error_code ignored;
        fs::remove(temporary, ignored);
        throw std::runtime_error("cannot write level dump '" + path + "': " + error.what());
    }
}

std::pair<int, int> dump_image_size(const PyramidSnapshot& snapshot) {
    int width = snapshot.padded_width, height = snapshot.padded_height;
    for (const auto& [key, value] : snapshot.attributes) {
        if (key == "width") width = static_cast<int>(whole_number(value, "hab.width", 1, kIntMax));
        if (key == "height") height = static_cast<int>(whole_number(value, "hab.height", 1, kIntMax));
    }
    return {width, height};
}

PyramidSnapshot read_level_dump(const std::string& path) {
    if (!fs::exists(path)) throw std::runtime_error("level dump '" + path + "' does not exist");
    if (!Imf::isOpenExrFile(path.c_str())) throw std::runtime_error("'" + path + "' is not an OpenEXR file");
    try {
        Imf::MultiPartInputFile file(path.c_str());
        PyramidSnapshot snapshot;
        for (int part = 0; part < file.parts(); ++part) {
            const Imf::Header& h = file.header(part);
            LevelSnapshot level;
            level.level = static_cast<int>(whole_number(attribute(h, "hab.level", path), "hab.level", 0, kIntMax));
            if (level.level != part) throw std::runtime_error("part " + std::to_string(part) + " holds level " + std::to_string(level.level));
            level.stride = static_cast<int>(whole_number(attribute(h, "hab.stride", path), "hab.stride", 1, kIntMax));
            level.n = static_cast<uint32_t>(
                whole_number(attribute(h, "hab.N_l", path), "hab.N_l", 0, std::numeric_limits<uint32_t>::max()));
            const Imath::Box2i data = h.dataWindow(), display = h.displayWindow();
            if (data.min.x != 0 || data.min.y != 0) throw std::runtime_error("a data window does not start at (0, 0)");
            level.width = data.max.x + 1;
            level.height = data.max.y + 1;
            if (part == 0) {
                snapshot.padded_width = display.max.x + 1;
                snapshot.padded_height = display.max.y + 1;
                const std::string pass = attribute(h, "hab.pass", path);
                snapshot.pass = pass == "end" ? -1 : whole_number(pass, "hab.pass", 0, std::numeric_limits<long long>::max());
                for (auto it = h.begin(); it != h.end(); ++it) {
                    const std::string name = it.name();
                    if (name.rfind("hab.", 0) != 0 || name == "hab.level" || name == "hab.stride" || name == "hab.N_l" ||
                        name == "hab.pass") {
                        continue;
                    }
                    if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) {
                        snapshot.attributes.emplace_back(name.substr(4), s->value());
                    }
                }
            }
            const size_t count = static_cast<size_t>(level.width) * static_cast<size_t>(level.height);
            for (const RgbChannels& group : kRgbChannels) (level.*group.field).resize(count);
            level.samples.resize(count);
            std::vector<uint32_t> flags(count);
            Imf::FrameBuffer fb;
            const size_t pixel = sizeof(Rgb), row = pixel * static_cast<size_t>(level.width);
            for (const RgbChannels& group : kRgbChannels) {
                for (int c = 0; c < kChannels; ++c) {
                    const std::string name = channel(group.prefix, c);
                    if (h.channels().findChannel(name) == nullptr) throw std::runtime_error("a part lacks channel " + name);
                    fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>((level.*group.field).data()) +
                                                          sizeof(float) * static_cast<size_t>(c),
                                               pixel, row));
                }
            }
            const size_t urow = sizeof(uint32_t) * static_cast<size_t>(level.width);
            for (const char* name : {"samples", "flag"}) {
                if (h.channels().findChannel(name) == nullptr) throw std::runtime_error(std::string("a part lacks channel ") + name);
            }
            fb.insert("samples", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(level.samples.data()), sizeof(uint32_t), urow));
            fb.insert("flag", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(flags.data()), sizeof(uint32_t), urow));
            if (h.channels().findChannel(channel(kReflected.prefix, 0)) != nullptr) {
                level.reflected.resize(count);
                for (int c = 0; c < kChannels; ++c) {
                    const std::string name = channel(kReflected.prefix, c);
                    if (h.channels().findChannel(name) == nullptr) throw std::runtime_error("a part lacks channel " + name);
                    fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(level.reflected.data()) +
                                                          sizeof(float) * static_cast<size_t>(c),
                                               pixel, row));
                }
            }
            if (h.channels().findChannel(kZChannels[0].name) != nullptr) {
                const size_t frow = sizeof(float) * static_cast<size_t>(level.width);
                for (const ScalarChannel& z : kZChannels) {
                    if (h.channels().findChannel(z.name) == nullptr) throw std::runtime_error(std::string("a part lacks channel ") + z.name);
                    (level.*z.field).resize(count);
                    fb.insert(z.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>((level.*z.field).data()), sizeof(float), frow));
                }
                if (h.channels().findChannel("reasons") == nullptr) throw std::runtime_error("a part lacks channel reasons");
                level.reasons.resize(count);
                fb.insert("reasons", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(level.reasons.data()), sizeof(uint32_t), urow));
            }
            Imf::InputPart in(file, part);
            in.setFrameBuffer(fb);
            in.readPixels(0, level.height - 1);
            for (uint32_t f : flags) {
                if (f >= kPointFlagCount) throw std::runtime_error("flag value " + std::to_string(f) + " is not a point flag");
                level.flags.push_back(static_cast<PointFlag>(f));
            }
            snapshot.levels.push_back(std::move(level));
        }
        (void)dump_image_size(snapshot);  // hab.width and hab.height are numbers
        return snapshot;
    } catch (const std::exception& error) {
        throw std::runtime_error("cannot read level dump '" + path + "': " + error.what());
    }
}

}  // namespace hab

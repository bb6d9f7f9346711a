#include "cli/exr_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTestFile.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "cli/interrupt.hpp"

namespace hab {
namespace {

namespace fs = std::filesystem;

// The slices point straight into Image::pixels, so an Rgb must be three packed floats.
static_assert(sizeof(Rgb) == kChannels * sizeof(float));

constexpr const char* kChannelNames[kChannels] = {"R", "G", "B"};

// The R, G, B slices over an image's pixels. Slice::Make takes a const pointer for writing and
// reading alike; InputFile::readPixels writes through it, so read_exr passes its own image.
Imf::FrameBuffer rgb_frame_buffer(const Image& image, const Imath::Box2i& data_window) {
    const char* base = reinterpret_cast<const char*>(image.pixels.data());
    Imf::FrameBuffer frame_buffer;
    for (int c = 0; c < kChannels; ++c) {
        frame_buffer.insert(kChannelNames[c],
                            Imf::Slice::Make(Imf::FLOAT, base + static_cast<size_t>(c) * sizeof(float), data_window,
                                             sizeof(Rgb), sizeof(Rgb) * static_cast<size_t>(image.width)));
    }
    return frame_buffer;
}

std::string channel_names(const Imf::ChannelList& channels) {
    std::string names;
    for (auto it = channels.begin(); it != channels.end(); ++it) {
        if (!names.empty()) names += ", ";
        names += it.name();
    }
    return names.empty() ? "none" : names;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace

void close_checked(std::ofstream& stream, const std::string& path) {
    errno = 0;
    stream.close();
    if (!stream) {
        throw std::runtime_error("cannot write " + quoted(path) + (errno != 0 ? ": " + std::generic_category().message(errno) : ""));
    }
}

std::string temporary_path_for(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

void write_exr(const std::string& path, const Image& image, const ExrAttributes& attributes) {
    if (image.width < 1 || image.height < 1 ||
        image.pixels.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height)) {
        throw std::runtime_error("cannot write EXR " + quoted(path) + ": the image is empty or inconsistent (" +
                                 std::to_string(image.width) + "x" + std::to_string(image.height) + ", " +
                                 std::to_string(image.pixels.size()) + " pixels)");
    }
    const std::string temporary = temporary_path_for(path);
    const PendingTemporaryFile pending(temporary);
    try {
        Imf::Header header(image.width, image.height);
        header.compression() = Imf::ZIP_COMPRESSION;
        for (const char* name : kChannelNames) header.channels().insert(name, Imf::Channel(Imf::FLOAT));
        for (const auto& [key, value] : attributes) {
            header.insert(kExrAttributePrefix + key, Imf::StringAttribute(value));
        }
        {
            std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
            {
                Imf::StdOFStream out(stream, temporary.c_str());
                Imf::OutputFile file(out, header);
                file.setFrameBuffer(rgb_frame_buffer(image, header.dataWindow()));
                file.writePixels(image.height);
            }  // the line offsets are written here
            close_checked(stream, temporary);
        }
        fs::rename(temporary, path);
    } catch (const std::exception& error) {  // Iex::BaseExc and fs::filesystem_error alike
        std::error_code ignored;
        fs::remove(temporary, ignored);
        throw std::runtime_error("cannot write EXR " + quoted(path) + ": " + error.what());
    }
}

Image read_exr(const std::string& path) {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) throw std::runtime_error("EXR file " + quoted(path) + " does not exist");
    if (fs::is_directory(status)) throw std::runtime_error(quoted(path) + " is a directory, not an EXR file");
    if (!Imf::isOpenExrFile(path.c_str())) {
        throw std::runtime_error(quoted(path) + " is not an OpenEXR file (or cannot be read)");
    }
    try {
        Imf::InputFile file(path.c_str());
        const Imf::Header& header = file.header();
        for (const char* name : kChannelNames) {
            if (header.channels().findChannel(name) == nullptr) {
                throw std::runtime_error(std::string("it has no ") + name + " channel (channels: " +
                                         channel_names(header.channels()) + ")");
            }
        }
        const Imath::Box2i data_window = header.dataWindow();
        Image image(data_window.max.x - data_window.min.x + 1, data_window.max.y - data_window.min.y + 1);
        file.setFrameBuffer(rgb_frame_buffer(image, data_window));
        file.readPixels(data_window.min.y, data_window.max.y);
        return image;
    } catch (const std::exception& error) {
        throw std::runtime_error("cannot read EXR " + quoted(path) + ": " + error.what());
    }
}

ExrAttributes read_exr_attributes(const std::string& path) {
    try {
        Imf::InputFile file(path.c_str());
        const std::string prefix = kExrAttributePrefix;
        ExrAttributes attributes;
        for (auto it = file.header().begin(); it != file.header().end(); ++it) {
            const std::string name = it.name();
            const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
            if (text != nullptr && name.starts_with(prefix)) {
                attributes.emplace_back(name.substr(prefix.size()), text->value());
            }
        }
        return attributes;
    } catch (const std::exception& error) {
        throw std::runtime_error("cannot read the attributes of EXR " + quoted(path) + ": " + error.what());
    }
}

void check_output_path(const std::string& path) {
    if (path.empty()) throw std::runtime_error("the output path is empty");
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        throw std::runtime_error(quoted(path) + " is a directory; give a file name such as " +
                                 quoted((fs::path(path) / "image.exr").string()));
    }
    fs::path directory = fs::path(path).parent_path();
    if (directory.empty()) directory = ".";
    const fs::file_status status = fs::status(directory, ec);
    if (!fs::exists(status)) {
        throw std::runtime_error("cannot write " + quoted(path) + ": directory " + quoted(directory.string()) +
                                 " does not exist");
    }
    if (!fs::is_directory(status)) {
        throw std::runtime_error("cannot write " + quoted(path) + ": " + quoted(directory.string()) +
                                 " is not a directory");
    }
    // Permission bits do not tell (root, ACLs, read-only mounts): create the temporary file
    // write_exr would create, and remove it again.
    const std::string probe = temporary_path_for(path);
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
        const std::string reason = std::generic_category().message(errno);
        throw std::runtime_error("cannot write " + quoted(path) + ": cannot create files in directory " +
                                 quoted(directory.string()) + " (" + reason + ")");
    }
    ::close(fd);
    ::unlink(probe.c_str());
}

}  // namespace hab

#pragma once
// OpenEXR output and input of hab::Image, and the output-path checks the commands run before
// rendering. Images are scanline float32 RGB (channels R, G, B, ZIP compression); metadata
// travels as string attributes named "hab.<key>".
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "hw_model/image.hpp"

namespace hab {

// Ordered key -> value pairs; written as the string attributes "hab.<key>".
using ExrAttributes = std::vector<std::pair<std::string, std::string>>;

inline constexpr const char* kExrAttributePrefix = "hab.";

// Writes `image` to "<path>.tmp-<pid>" and renames it over `path` only when the whole file
// was written; on any failure the temporary file is removed. Throws std::runtime_error naming
// the path and the problem.
void write_exr(const std::string& path, const Image& image, const ExrAttributes& attributes = {});

// Reads channels R, G, B as float (half or uint files are converted). Throws
// std::runtime_error naming the path when it is missing, unreadable, not an OpenEXR file or
// lacks one of R, G, B.
Image read_exr(const std::string& path);

// The "hab.*" string attributes of an EXR file, prefix stripped, in header (name) order.
ExrAttributes read_exr_attributes(const std::string& path);

// Closes a file written through `stream` and throws std::runtime_error naming `path` when any
// of it could not be written (a full disk shows only here when the whole file fit the buffer:
// OpenEXR's destructors and stb's writer ignore such errors).
void close_checked(std::ofstream& stream, const std::string& path);

// The temporary file write_exr writes first: "<path>.tmp-<pid>".
std::string temporary_path_for(const std::string& path);

// Fails fast, before any rendering: throws std::runtime_error naming the path when its
// directory does not exist, is not a directory or is not writable (a file is actually created
// there and removed, so read-only mounts and ACLs are caught too), or when path itself is a
// directory.
void check_output_path(const std::string& path);

}  // namespace hab

// libFuzzer target: the per-level dump reader (cli/level_dump.cpp, read_level_dump) and the
// image reader it shares OpenEXR with (cli/exr_io.cpp, read_exr). Both take a path, so the
// bytes are written to a temporary file first (one per process, reused).
//
// Documented outcome of both readers on a bad file: std::runtime_error naming the path.
// Anything else escaping, or any sanitizer report, is a finding: abort().
//
// OpenEXR 3.1 allocates what a header declares (an attribute's size, a preview's width x
// height) before it finds the file too short, so a few bytes can ask for gigabytes. In the
// normal build that is harmless (untouched memory, then "Early end of file"); under ASan every
// such allocation is slow and may exceed libFuzzer's memory limit. So this target replaces the
// global operator new: an allocation above 64 MiB throws std::bad_alloc, as a system that
// cannot give it would, which the readers must turn into their documented error like any
// other. Everything else still goes through ASan's malloc.
#include <unistd.h>

#include <cstddef>
#include <new>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <OpenEXR/ImfHeader.h>

#include "cli/exr_io.hpp"
#include "cli/level_dump.hpp"

namespace {

const std::string& scratch_path() {
    static const std::string path = [] {
        const char* dir = std::getenv("TMPDIR");
        return (std::filesystem::path(dir != nullptr && *dir != '\0' ? dir : "/tmp") /
                ("hab-fuzz-dump-" + std::to_string(::getpid()) + ".exr"))
            .string();
    }();
    return path;
}

void expect_runtime_error_naming_path(const char* reader, const std::exception& error, const std::string& path) {
    if (dynamic_cast<const std::runtime_error*>(&error) == nullptr) {
        std::fprintf(stderr, "fuzz_dump: %s: undocumented exception: %s\n", reader, error.what());
        std::abort();
    }
    if (std::string(error.what()).find(path) == std::string::npos) {
        std::fprintf(stderr, "fuzz_dump: %s: message does not name the file: %s\n", reader, error.what());
        std::abort();
    }
}

constexpr size_t kAllocationLimit = size_t{64} << 20;

void* limited_allocation(size_t size, size_t alignment = 0) {
    if (size > kAllocationLimit) throw std::bad_alloc();
    if (size == 0) size = 1;
    void* p = alignment > alignof(std::max_align_t) ? std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment)
                                                    : std::malloc(size);
    if (p == nullptr) throw std::bad_alloc();
    return p;
}

}  // namespace

void* operator new(size_t size) { return limited_allocation(size); }
void* operator new[](size_t size) { return limited_allocation(size); }
void* operator new(size_t size, std::align_val_t a) { return limited_allocation(size, static_cast<size_t>(a)); }
void* operator new[](size_t size, std::align_val_t a) { return limited_allocation(size, static_cast<size_t>(a)); }
void* operator new(size_t size, const std::nothrow_t&) noexcept {
    try {
        return limited_allocation(size);
    } catch (const std::bad_alloc&) {
        return nullptr;
    }
}
void* operator new[](size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    // A header may claim any data window, and the readers allocate what it claims before
    // OpenEXR finds the pixels missing: up to 256 x 256 (OpenEXR's own limit, checked when
    // it reads a header) keeps an input's memory and time small, so the fuzzer spends its time
    // on the parsing instead of on zero-filling gigabytes. A larger claim is an error like any
    // other bad header (hab itself sets no limit: a real dump may be that large).
    static const bool limited = [] {
        Imf::Header::setMaxImageSize(256, 256);
        Imf::Header::setMaxTileSize(256, 256);
        return true;
    }();
    (void)limited;
    const std::string& path = scratch_path();
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
        if (!out) {
            std::fprintf(stderr, "fuzz_dump: cannot write %s\n", path.c_str());
            std::abort();
        }
    }
    try {
        const hab::PyramidSnapshot snapshot = hab::read_level_dump(path);
        (void)hab::dump_image_size(snapshot);
    } catch (const std::exception& error) {
        expect_runtime_error_naming_path("read_level_dump", error, path);
    }
    try {
        (void)hab::read_exr(path);
    } catch (const std::exception& error) {
        expect_runtime_error_naming_path("read_exr", error, path);
    }
    return 0;
}

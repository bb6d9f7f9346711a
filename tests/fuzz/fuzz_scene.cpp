// libFuzzer target: the JSON scene-file parser (raster/scene_file.*, parse_scene_file). Mesh
// and texture paths resolve against scenes/ (HAB_FUZZ_SCENE_DIR), so the seeds (copies of the
// scene files there) reach the OBJ, glTF and PNG readers too.
//
// Documented outcome on a bad scene: hab::SceneFileError. Anything else escaping, or any
// sanitizer report, is a finding: abort().
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "raster/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        (void)hab::parse_scene_file(text, HAB_FUZZ_SCENE_DIR, "fuzz.json");
    } catch (const hab::SceneFileError&) {
        return 0;
    } catch (const std::exception& error) {
        std::fprintf(stderr, "fuzz_scene: undocumented exception: %s\n", error.what());
        std::abort();
    }
    return 0;
}

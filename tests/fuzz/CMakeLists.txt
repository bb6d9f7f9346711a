# Fuzz targets (docs/design.md, "Fuzzing"). Two uses of the same sources:
# - HAB_FUZZ=ON (tools/fuzz, clang): libFuzzer executables with ASan and UBSan, built from
#   their own instrumented copies of the few libraries they need; nothing else is built.
# - the normal build: replay executables (replay_main.cpp instead of libFuzzer) that CTest
#   runs over the seed corpora and the regression inputs (corpus/<target>, regressions/<target>).
set(HAB_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(HAB_FUZZ_SCENE_FILE_SOURCE ${CMAKE_SOURCE_DIR}/raster/scene_file.cpp)

if(HAB_FUZZ)
  set(HAB_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  file(GLOB HAB_FUZZ_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/hw_model/*.cpp ${CMAKE_SOURCE_DIR}/hw_model/controller/*.cpp)
  add_library(hab_fuzz_core STATIC ${HAB_FUZZ_CORE_SOURCES})
  target_include_directories(hab_fuzz_core PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(hab_fuzz_core PUBLIC nlohmann_json::nlohmann_json fmt::fmt)
  add_library(hab_fuzz_io STATIC ${CMAKE_SOURCE_DIR}/cli/exr_io.cpp ${CMAKE_SOURCE_DIR}/cli/level_dump.cpp
                                 ${CMAKE_SOURCE_DIR}/cli/interrupt.cpp)
  target_link_libraries(hab_fuzz_io PUBLIC hab_fuzz_core OpenEXR::OpenEXR)
  set(HAB_FUZZ_LIBRARIES hab_fuzz_core hab_fuzz_io)
  function(hab_fuzz_target name)
    add_executable(${name} ${HAB_FUZZ_DIR}/${name}.cpp)
    target_compile_options(${name} PRIVATE ${HAB_FUZZ_FLAGS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE ${ARGN})
  endfunction()
  foreach(library ${HAB_FUZZ_LIBRARIES})
    target_compile_options(${library} PRIVATE ${HAB_FUZZ_FLAGS})
  endforeach()
else()
  function(hab_fuzz_target name)
    add_executable(${name}_replay ${HAB_FUZZ_DIR}/${name}.cpp ${HAB_FUZZ_DIR}/replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE ${ARGN})
    string(REGEX REPLACE "^fuzz_" "" corpus ${name})
    add_test(NAME "fuzz replay: ${corpus}"
             COMMAND ${name}_replay ${HAB_FUZZ_DIR}/corpus/${corpus} ${HAB_FUZZ_DIR}/regressions/${corpus})
  endfunction()
endif()

if(HAB_FUZZ)
  hab_fuzz_target(fuzz_config hab_fuzz_core)
  hab_fuzz_target(fuzz_dump hab_fuzz_io)
else()
  hab_fuzz_target(fuzz_config hab_core)
  hab_fuzz_target(fuzz_dump hab_cli)
endif()

# The scene-file parser is built only once raster/scene_file.cpp exists.
if(EXISTS ${HAB_FUZZ_SCENE_FILE_SOURCE})
  if(HAB_FUZZ)
    # The renderer-independent part of raster/: everything but the Vulkan renderer itself.
    file(GLOB HAB_FUZZ_RASTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/raster/*.cpp)
    list(FILTER HAB_FUZZ_RASTER_SOURCES EXCLUDE REGEX ".*/vulkan_[^/]*\\.cpp$")
    find_package(Vulkan REQUIRED)
    find_package(tinyobjloader REQUIRED)
    find_package(TinyGLTF REQUIRED)
    add_library(hab_fuzz_raster STATIC ${HAB_FUZZ_RASTER_SOURCES})
    target_compile_options(hab_fuzz_raster PRIVATE ${HAB_FUZZ_FLAGS})
    target_link_libraries(hab_fuzz_raster PUBLIC hab_fuzz_core PkgConfig::STB Vulkan::Headers
                          tinyobjloader::tinyobjloader_double TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
    hab_fuzz_target(fuzz_scene hab_fuzz_raster)
    set(scene_target fuzz_scene)
  else()
    hab_fuzz_target(fuzz_scene hab_raster)
    set(scene_target fuzz_scene_replay)
  endif()
  # Relative mesh and texture paths resolve against scenes/, whose scene files are the seeds.
  target_compile_definitions(${scene_target} PRIVATE HAB_FUZZ_SCENE_DIR="${CMAKE_SOURCE_DIR}/scenes")
endif()

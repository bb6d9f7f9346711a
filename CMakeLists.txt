cmake_minimum_required(VERSION 3.25)
project(hab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_package(OpenEXR 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(Python3 COMPONENTS Interpreter REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

option(HAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(HAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The libFuzzer targets alone (clang; tools/fuzz, docs/design.md "Fuzzing"): nothing else is built.
option(HAB_FUZZ "Build only the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(HAB_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# hw_model: the golden model, samplers, lattice and the renderer interface. No Vulkan, no I/O.
file(GLOB HAB_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/hw_model/*.cpp ${CMAKE_SOURCE_DIR}/hw_model/controller/*.cpp)
add_library(hab_core STATIC ${HAB_CORE_SOURCES})
target_include_directories(hab_core PUBLIC ${CMAKE_SOURCE_DIR})
# The controller model (hw_model/controller) reads its configuration and writes statistics as JSON.
target_link_libraries(hab_core PUBLIC nlohmann_json::nlohmann_json fmt::fmt)

# raster: renderers behind the renderer interface: the analytic CPU scenes and the Vulkan
# rasterizer, whose GLSL (shaders/) is compiled to SPIR-V and embedded at build time.
find_package(Vulkan REQUIRED)
find_package(glfw3 3.3 REQUIRED)
include(${CMAKE_SOURCE_DIR}/cmake/HabShaders.cmake)
file(GLOB HAB_SHADER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.vert ${CMAKE_SOURCE_DIR}/shaders/*.frag)
hab_embed_shaders(${CMAKE_BINARY_DIR}/generated/hab_shaders.cpp ${HAB_SHADER_SOURCES})
file(GLOB HAB_RASTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/raster/*.cpp)
add_library(hab_raster STATIC ${HAB_RASTER_SOURCES} ${CMAKE_BINARY_DIR}/generated/hab_shaders.cpp)
target_link_libraries(hab_raster PUBLIC hab_core Vulkan::Vulkan)
# The scene file (raster/scene_file.cpp): Debian's tinyobjloader (double precision) and tinygltf,
# textures through stb_image.
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
target_link_libraries(hab_raster PRIVATE tinyobjloader::tinyobjloader_double TinyGLTF::TinyGLTF PkgConfig::STB
                      nlohmann_json::nlohmann_json)

# cli: the `hab` command and its image I/O.
file(GLOB HAB_CLI_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.cpp)
list(FILTER HAB_CLI_LIB_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(hab_cli STATIC ${HAB_CLI_LIB_SOURCES})
target_link_libraries(hab_cli PUBLIC hab_raster OpenEXR::OpenEXR nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt PkgConfig::STB glfw)
# FLIP runs through the checkout's tools/flip_error.py and .venv (cli/flip.cpp).
target_compile_definitions(hab_cli PRIVATE HAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# `hab --version` names the commit it was built from (cmake/HabCommit.cmake, run at every build).
add_custom_target(hab_commit
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/hab_commit.cpp
                          -P ${CMAKE_SOURCE_DIR}/cmake/HabCommit.cmake
                  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/hab_commit.cpp
                  COMMENT "hab --version: the checkout's commit")
add_executable(hab ${CMAKE_SOURCE_DIR}/cli/main.cpp ${CMAKE_BINARY_DIR}/generated/hab_commit.cpp)
add_dependencies(hab hab_commit)
target_link_libraries(hab PRIVATE hab_cli)

enable_testing()
add_subdirectory(tests)

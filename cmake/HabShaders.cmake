# Compiles GLSL to SPIR-V at build time with glslangValidator (dependencies on #included
# headers tracked through its --depfile) and embeds the words in a generated C++ source that
# defines hab::embedded_shader(name) (raster/vulkan_shaders.hpp).
find_program(HAB_GLSLANG glslangValidator)
if(NOT HAB_GLSLANG)
  message(FATAL_ERROR "glslangValidator not found: the Vulkan renderer's shaders are compiled at build time. "
                      "Install Debian's glslang-tools (tools/install-deps does) or set HAB_GLSLANG to its path.")
endif()

# hab_embed_shaders(<output .cpp> <shader sources...>)
function(hab_embed_shaders output)
  set(spv_files)
  foreach(source ${ARGN})
    get_filename_component(name ${source} NAME)
    set(spv ${CMAKE_BINARY_DIR}/shaders/${name}.spv)
    set(dep ${CMAKE_BINARY_DIR}/shaders/${name}.d)
    add_custom_command(
      OUTPUT ${spv}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/shaders
      COMMAND ${HAB_GLSLANG} -V --target-env vulkan1.3 -I${CMAKE_SOURCE_DIR}/shaders --quiet
              --depfile ${dep} -o ${spv} ${source}
      MAIN_DEPENDENCY ${source}
      DEPFILE ${dep}
      COMMENT "glslangValidator ${name}"
      VERBATIM)
    list(APPEND spv_files ${spv})
  endforeach()
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${output} "-DINPUTS=${spv_files}" -P ${CMAKE_SOURCE_DIR}/cmake/HabEmbedSpirv.cmake
    DEPENDS ${spv_files} ${CMAKE_SOURCE_DIR}/cmake/HabEmbedSpirv.cmake
    COMMENT "Embedding SPIR-V in ${output}"
    VERBATIM)
endfunction()

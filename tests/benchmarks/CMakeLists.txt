# Benchmarks print figures; they are not tests. Build with `cmake --build build --target benchmarks`.
file(GLOB HAB_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_custom_target(benchmarks)
foreach(source ${HAB_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE hab_cli)
  add_dependencies(benchmarks ${name})
endforeach()

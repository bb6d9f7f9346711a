include(Catch)

add_library(hab_catch_main OBJECT catch_main.cpp)
target_link_libraries(hab_catch_main PUBLIC Catch2::Catch2)

# One executable per tests/test_*.cpp, its Catch2 test cases discovered by CTest.
file(GLOB HAB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${HAB_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE hab_catch_main hab_cli)
  target_compile_definitions(${name} PRIVATE
    HAB_EXE="$<TARGET_FILE:hab>"
    HAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name} hab)
  # --warn NoTests: a CTest entry whose filter matches no test case fails instead of passing
  # empty (a ';' in a test case's name splits it in CTest: such a test never ran).
  catch_discover_tests(${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests)
endforeach()

# Python checks that read hab's outputs with tools nobody here wrote.
set(HAB_PYTHON "${CMAKE_SOURCE_DIR}/.venv/bin/python")
if(NOT EXISTS ${HAB_PYTHON})
  set(HAB_PYTHON ${Python3_EXECUTABLE})
endif()
file(GLOB HAB_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(source ${HAB_PY_TESTS})
  get_filename_component(name ${source} NAME_WE)
  add_test(NAME "python: ${name}" COMMAND ${HAB_PYTHON} -m pytest -q ${source})
  set_tests_properties("python: ${name}" PROPERTIES ENVIRONMENT "HAB_EXE=$<TARGET_FILE:hab>")
endforeach()

add_subdirectory(benchmarks)
# The fuzz targets' seeds and regression inputs, replayed (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)

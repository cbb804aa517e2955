# The shared solver conformance suite (qp_problems.h, conformance_suite.h) as a static library.
# A solver folder includes this file and links `vfkit_conformance` to its test:
#   include(${PROJECT_SOURCE_DIR}/tests/conformance/conformance.cmake)
#   vfkit_add_plugin(<id> KIND solver SOURCES ... TEST <id>_test.cpp TEST_LINK vfkit_conformance)
include_guard(GLOBAL)
# Only the tests and the benchmarks link it: a library-only build (docs/extending.md) skips it.
if(NOT VFKIT_BUILD_TESTS AND NOT VFKIT_BUILD_BENCHMARKS)
  return()
endif()

if(NOT TARGET GTest::gtest)
  find_package(GTest REQUIRED)
endif()
add_library(vfkit_conformance STATIC
  ${CMAKE_CURRENT_LIST_DIR}/qp_problems.cpp
  ${CMAKE_CURRENT_LIST_DIR}/conformance_suite.cpp
  ${CMAKE_CURRENT_LIST_DIR}/maros_meszaros.cpp)
target_include_directories(vfkit_conformance PUBLIC ${CMAKE_CURRENT_LIST_DIR})
# The Maros-Meszaros problems (maros_meszaros.h) are read from the source tree.
target_compile_definitions(vfkit_conformance PRIVATE
  VFKIT_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_link_libraries(vfkit_conformance PUBLIC vfkit::core GTest::gtest)

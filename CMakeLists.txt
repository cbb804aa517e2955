cmake_minimum_required(VERSION 3.25)
project(vfkit VERSION 0.1.0 LANGUAGES CXX)

# Release unless told otherwise: the controller is measured, and Debug Eigen is 50x slower.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# A library-only build for installing the SDK (core, plugins, the vfkit program, headers and
# CMake package): -DVFKIT_BUILD_TESTS=OFF -DVFKIT_BUILD_BENCHMARKS=OFF -DVFKIT_BUILD_PYTHON=OFF
# (VFKIT_FUZZ is off by default), or `cmake --preset library` (docs/extending.md).
option(VFKIT_WERROR "Treat compiler warnings as errors" OFF)
option(VFKIT_BUILD_TESTS "Build the test suite" ON)
option(VFKIT_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(VFKIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VFKIT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ASan + UBSan)" OFF)
option(VFKIT_PRECOMPILED_HEADERS "Precompile the common headers (GCC, clang): a third less build time" ON)

include(GNUInstallDirs)
# One layout for the build tree and the install prefix: bin/vfkit finds its plugins in
# ../lib/vfkit/plugins relative to itself.
set(VFKIT_PLUGIN_SUBDIR "${CMAKE_INSTALL_LIBDIR}/vfkit/plugins")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(VFKIT_WERROR)
  add_compile_options(-Werror)
endif()
# Eigen falls back to its own aligned allocator under ASan (its glibc test excludes
# __SANITIZE_ADDRESS__), whose free reads a header that plain malloc does not write. A template
# instantiated in a Debian library built without ASan (liborocos-kdl's Eigen assignment, found
# first by the dynamic linker) then allocates with malloc what vfkit's destructors free with
# the fallback: a heap-buffer-overflow report that is a mismatch, not a bug of either. ASan's
# malloc is 16-byte aligned on x86-64 (glibc's is too, which is why Eigen trusts it), so the
# sanitized builds keep Eigen on malloc, as every other build and library does.
set(vfkit_sanitized_eigen -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
if(VFKIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
                      ${vfkit_sanitized_eigen})
  add_link_options(-fsanitize=address,undefined)
  # GCC's -Wmaybe-uninitialized is unreliable under ASan (its instrumentation defeats the flow
  # analysis): GCC 12 reports libstdc++'s own <regex> and <functional>, which -Werror turns
  # into a failed build. The sanitizer itself checks what the warning guesses at.
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
if(VFKIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VFKIT_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Everything is instrumented for coverage and sanitized; only the fuzz programs link the
  # libFuzzer main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all ${vfkit_sanitized_eigen})
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

if(VFKIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

include(core/cmake/vfkit_add_plugin.cmake)
include(core/cmake/vfkit_add_library.cmake)
# vfkit::testing, the checks plugin tests share (tests/testing.cmake), before the plugins.
include(GNUInstallDirs)
include(tests/testing.cmake)

add_subdirectory(core)
# vfkit::client, the robot side of `vfkit serve` (tools/client); vfkit::sim, the simulation
# harness of `vfkit run` (tools/sim).
add_subdirectory(tools/client)
add_subdirectory(tools/sim)

# Every folder under plugins/, solvers/ and robots/ with a CMakeLists.txt is one plugin.
foreach(kind_dir plugins solvers robots)
  file(GLOB plugin_dirs LIST_DIRECTORIES true "${PROJECT_SOURCE_DIR}/${kind_dir}/*")
  list(SORT plugin_dirs)
  foreach(dir IN LISTS plugin_dirs)
    if(EXISTS "${dir}/CMakeLists.txt")
      add_subdirectory("${dir}")
    endif()
  endforeach()
endforeach()

add_subdirectory(tools)
if(VFKIT_BUILD_TESTS)
  add_subdirectory(tests)
elseif(VFKIT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(VFKIT_PRECOMPILED_HEADERS)
  include(core/cmake/vfkit_precompiled_headers.cmake)
  vfkit_precompile_targets()
endif()

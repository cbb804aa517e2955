# vfkit_precompile_targets(): precompiled headers for the in-tree build (GCC or clang).
#
# Every translation unit of vfkit includes the standard library, Eigen and nlohmann/json, about
# 190 000 preprocessed lines that take half of its compile time. A compiler uses a precompiled
# header only in a compilation with the same code-generation flags, so each kind of target
# reuses one header precompiled by a small owner target of that kind:
#   vfkit_core                   its own (a shared library: -fPIC)
#   plugins (vfkit_add_plugin)   vfkit_pch_plugin (a module: -fPIC, hidden visibility,
#                                -fno-gnu-unique)
#   test programs (gtest)        vfkit_pch_test (a program: -fPIE, with GoogleTest)
#   other programs               vfkit_pch_program (a program: -fPIE)
# The header is forced into every source of those targets, so a source that forgets an include
# of the list still compiles here: -DVFKIT_PRECOMPILED_HEADERS=OFF compiles each source on its
# own includes.
include_guard(GLOBAL)

set(vfkit_precompiled_headers
    <algorithm> <cmath> <cstdint> <filesystem> <functional> <limits> <memory> <optional>
    <span> <string> <string_view> <vector> <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp>)

# All build-system targets defined in `dir` and the folders below it.
function(vfkit_collect_targets dir out)
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    vfkit_collect_targets("${sub}" sub_targets)
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(vfkit_precompile_targets)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "^(GNU|Clang)$")
    return()
  endif()
  set(owner_dir "${PROJECT_BINARY_DIR}/precompiled_headers")
  file(WRITE "${owner_dir}/library_owner.cpp" "int vfkit_precompiled_header_owner() { return 0; }\n")
  file(WRITE "${owner_dir}/program_owner.cpp" "int main() { return 0; }\n")

  target_precompile_headers(vfkit_core PRIVATE ${vfkit_precompiled_headers})

  add_library(vfkit_pch_plugin MODULE "${owner_dir}/library_owner.cpp")
  target_link_libraries(vfkit_pch_plugin PRIVATE vfkit::core)
  target_compile_options(vfkit_pch_plugin PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-gnu-unique>)
  set_target_properties(vfkit_pch_plugin PROPERTIES
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    # No <target>_EXPORTS macro: a header precompiled with a macro its user lacks is refused.
    DEFINE_SYMBOL ""
    LIBRARY_OUTPUT_DIRECTORY "${owner_dir}")
  target_precompile_headers(vfkit_pch_plugin PRIVATE ${vfkit_precompiled_headers})

  add_executable(vfkit_pch_program "${owner_dir}/program_owner.cpp")
  target_link_libraries(vfkit_pch_program PRIVATE vfkit::core)
  set_target_properties(vfkit_pch_program PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${owner_dir}")
  target_precompile_headers(vfkit_pch_program PRIVATE ${vfkit_precompiled_headers})

  set(have_gtest FALSE)
  if(TARGET GTest::gtest)
    set(have_gtest TRUE)
    add_executable(vfkit_pch_test "${owner_dir}/program_owner.cpp")
    target_link_libraries(vfkit_pch_test PRIVATE vfkit::core GTest::gtest)
    set_target_properties(vfkit_pch_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${owner_dir}")
    target_precompile_headers(vfkit_pch_test PRIVATE ${vfkit_precompiled_headers}
                                                     <gtest/gtest.h>)
  endif()

  vfkit_collect_targets("${PROJECT_SOURCE_DIR}" targets)
  foreach(target IN LISTS targets)
    if(target MATCHES "^vfkit_pch_")
      continue()
    endif()
    get_target_property(type ${target} TYPE)
    get_target_property(visibility ${target} CXX_VISIBILITY_PRESET)
    get_target_property(links ${target} LINK_LIBRARIES)
    # Plugins made by vfkit_add_plugin (hidden visibility; the test suite's probe plugins keep
    # the default and compile without).
    if(type STREQUAL "MODULE_LIBRARY" AND visibility STREQUAL "hidden")
      target_precompile_headers(${target} REUSE_FROM vfkit_pch_plugin)
    elseif(type STREQUAL "EXECUTABLE")
      if(have_gtest AND links MATCHES "GTest::")
        target_precompile_headers(${target} REUSE_FROM vfkit_pch_test)
      else()
        target_precompile_headers(${target} REUSE_FROM vfkit_pch_program)
      endif()
    endif()
  endforeach()
endfunction()

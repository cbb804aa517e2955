# vfkit_add_plugin(<id> KIND <robot|primitive|solver> SOURCES <src>... [LINK <target>...]
#                  [VERSION <semver>] [TEST <test-src>...] [TEST_LINK <target>...]
#                  [NO_INSTALL])
#
# Adds the plugin <id>: a MODULE library vfkit_<kind>_<id>.so (the registry finds plugins by
# this file name and opens a library only when its plugin is asked for) with hidden
# visibility, linked to vfkit::core, whose id and version reach the code as
# VFKIT_PLUGIN_NAME / VFKIT_PLUGIN_VERSION (so the id is written once), built into
# <libdir>/vfkit/plugins and installed there. TEST sources become a
# GoogleTest executable `<id>_test` registered with ctest; it finds the plugin through the
# VFKIT_PLUGIN_PATH environment variable set to the plugin's folder.
#
# The same file is installed with the CMake package, so out-of-tree plugins build identically.
include_guard(GLOBAL)

function(vfkit_add_plugin id)
  cmake_parse_arguments(PARSE_ARGV 1 arg "NO_INSTALL" "KIND;VERSION" "SOURCES;LINK;TEST;TEST_LINK")
  if(NOT id MATCHES "^[a-z][a-z0-9_]*$")
    message(FATAL_ERROR "vfkit_add_plugin: id '${id}' must be snake_case ([a-z][a-z0-9_]*)")
  endif()
  if(NOT arg_KIND MATCHES "^(robot|primitive|solver)$")
    message(FATAL_ERROR "vfkit_add_plugin(${id}): KIND must be robot, primitive or solver")
  endif()
  if(NOT arg_SOURCES)
    message(FATAL_ERROR "vfkit_add_plugin(${id}): SOURCES is required")
  endif()
  if(NOT arg_VERSION)
    if(DEFINED PROJECT_VERSION AND NOT PROJECT_VERSION STREQUAL "")
      set(arg_VERSION "${PROJECT_VERSION}")
    else()
      set(arg_VERSION "0.1.0")
    endif()
  endif()
  if(NOT DEFINED VFKIT_PLUGIN_SUBDIR)
    include(GNUInstallDirs)
    set(VFKIT_PLUGIN_SUBDIR "${CMAKE_INSTALL_LIBDIR}/vfkit/plugins")
  endif()
  if(NOT DEFINED VFKIT_PLUGIN_OUTPUT_DIR)
    set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/${VFKIT_PLUGIN_SUBDIR}")
  endif()
  # The test finds the plugin through VFKIT_PLUGIN_PATH, and the registry refuses relative
  # search-path entries: make the folder absolute.
  get_filename_component(VFKIT_PLUGIN_OUTPUT_DIR "${VFKIT_PLUGIN_OUTPUT_DIR}" ABSOLUTE
                         BASE_DIR "${CMAKE_CURRENT_BINARY_DIR}")

  # In tree the plugin is installed next to libvfkit_core; out of tree (VFKIT_CORE_LIBRARY_DIR
  # set by vfkitConfig.cmake) it may go to another prefix, so it also looks in the package's.
  set(install_rpath "$ORIGIN/../..")
  if(DEFINED VFKIT_CORE_LIBRARY_DIR)
    list(APPEND install_rpath "${VFKIT_CORE_LIBRARY_DIR}")
  endif()

  add_library(${id} MODULE ${arg_SOURCES})
  target_link_libraries(${id} PRIVATE vfkit::core ${arg_LINK})
  # GCC marks template statics STB_GNU_UNIQUE, which silently makes a library impossible to
  # unload; plugins must unload when their last object dies.
  target_compile_options(${id} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-gnu-unique>)
  target_compile_definitions(${id} PRIVATE VFKIT_PLUGIN_NAME="${id}"
                                           VFKIT_PLUGIN_VERSION="${arg_VERSION}")
  set_target_properties(${id} PROPERTIES
    PREFIX "vfkit_${arg_KIND}_"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY "${VFKIT_PLUGIN_OUTPUT_DIR}"
    INSTALL_RPATH "${install_rpath}")
  if(NOT arg_NO_INSTALL)
    install(TARGETS ${id} LIBRARY DESTINATION "${VFKIT_PLUGIN_SUBDIR}" COMPONENT plugins)
  endif()

  if(arg_TEST AND (NOT DEFINED VFKIT_BUILD_TESTS OR VFKIT_BUILD_TESTS))
    if(NOT TARGET GTest::gtest_main)
      find_package(GTest REQUIRED)
    endif()
    add_executable(${id}_test ${arg_TEST})
    target_link_libraries(${id}_test PRIVATE vfkit::core GTest::gtest_main ${arg_TEST_LINK})
    target_compile_definitions(${id}_test PRIVATE VFKIT_PLUGIN_NAME="${id}"
                                                  VFKIT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_dependencies(${id}_test ${id})
    add_test(NAME ${id}_test COMMAND ${id}_test)
    set_tests_properties(${id}_test PROPERTIES
      ENVIRONMENT "VFKIT_PLUGIN_PATH=${VFKIT_PLUGIN_OUTPUT_DIR}"
      LABELS "unit;${arg_KIND}")
  endif()
endfunction()

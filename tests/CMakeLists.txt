add_library(vfkit_test_support STATIC support/allocation_counter.cpp)
target_include_directories(vfkit_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vfkit_test_support PUBLIC ${CMAKE_DL_LIBS})

add_subdirectory(plugins)

# vfkit_core_test(<name> [LINK ...]): tests/<name>.cpp as a GoogleTest program run by ctest.
function(vfkit_core_test name)
  cmake_parse_arguments(arg "" "" "LINK;DEPENDS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE vfkit::core GTest::gtest_main ${arg_LINK})
  target_compile_definitions(${name} PRIVATE
    VFKIT_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/test_plugins"
    VFKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VFKIT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    VFKIT_EXECUTABLE="$<TARGET_FILE:vfkit>")
  if(arg_DEPENDS)
    add_dependencies(${name} ${arg_DEPENDS})
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "core")
endfunction()

vfkit_core_test(params_test)
vfkit_core_test(assembly_test)
vfkit_core_test(polytope_test)
vfkit_core_test(qp_dump_test)
vfkit_core_test(plugin_registry_test LINK ${CMAKE_DL_LIBS}
  DEPENDS lifetime_probe duplicate_a duplicate_b test_wrong_abi test_no_descriptor
          test_malformed_descriptor test_not_a_plugin test_unresolved_symbol)
vfkit_core_test(cli_test LINK nlohmann_json::nlohmann_json DEPENDS vfkit)
vfkit_core_test(controller_test LINK vfkit_test_support
  DEPENDS planar_nlink stay_on_point follow_input qp)
vfkit_core_test(failsafe_test
  DEPENDS planar_nlink stay_on_point follow_input qp lsi sqp nan_arm scripted_solver)
vfkit_core_test(failsafe_property_test
  DEPENDS planar_nlink steady_hand stay_on_point stay_above_plane follow_input qp lsi sqp)
set_tests_properties(failsafe_property_test PROPERTIES LABELS "core;property")
vfkit_core_test(numerical_robustness_test
  DEPENDS planar_nlink steady_hand stay_on_point follow_input qp lsi sqp)
vfkit_core_test(hostile_files_test
  DEPENDS vfkit planar_nlink stay_on_point stay_above_plane follow_input qp)

# Plugins that exist only for the loader tests. Good ones go to test_plugins/good, the broken
# ones to test_plugins/broken, and the duplicate pair to test_plugins/duplicate_{a,b}: never
# into the real plugin folder, never installed.
set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/test_plugins/good")
vfkit_add_plugin(lifetime_probe KIND primitive SOURCES lifetime_probe.cpp NO_INSTALL)

# Each broken library is named as a primitive plugin (vfkit_primitive_<name>.so), so the
# registry indexes it and opens it when asked for it by name or when listing.
set(broken_dir "${PROJECT_BINARY_DIR}/test_plugins/broken")
foreach(name wrong_abi no_descriptor malformed_descriptor not_a_plugin unresolved_symbol)
  add_library(test_${name} MODULE ${name}.cpp)
  target_link_libraries(test_${name} PRIVATE vfkit::core)
  set_target_properties(test_${name} PROPERTIES
    PREFIX "vfkit_primitive_" OUTPUT_NAME ${name} LIBRARY_OUTPUT_DIRECTORY "${broken_dir}")
endforeach()
# Undefined symbols are the point of this one.
target_link_options(test_unresolved_symbol PRIVATE -Wl,--allow-shlib-undefined -Wl,-z,undefs)

foreach(copy a b)
  set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/test_plugins/duplicate_${copy}")
  add_library(duplicate_${copy} MODULE lifetime_probe.cpp)
  target_link_libraries(duplicate_${copy} PRIVATE vfkit::core)
  target_compile_definitions(duplicate_${copy} PRIVATE VFKIT_PLUGIN_NAME="lifetime_probe")
  set_target_properties(duplicate_${copy} PROPERTIES
    PREFIX "vfkit_primitive_" OUTPUT_NAME lifetime_probe CXX_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY "${VFKIT_PLUGIN_OUTPUT_DIR}")
endforeach()
unset(VFKIT_PLUGIN_OUTPUT_DIR)

# Libraries whose static constructor leaves a marker file: the registry must not open a
# library nobody asked for. One is named as a plugin (opened only by a full listing), the
# other is not (never opened, reported as misnamed).
set(marker_dir "${PROJECT_BINARY_DIR}/test_plugins/marker")
foreach(marker static_marker misnamed_marker)
  add_library(test_${marker} MODULE static_marker.cpp)
  target_compile_definitions(test_${marker} PRIVATE VFKIT_TEST_MARKER="${marker}")
  set_target_properties(test_${marker} PROPERTIES OUTPUT_NAME ${marker}
    LIBRARY_OUTPUT_DIRECTORY "${marker_dir}")
endforeach()
set_target_properties(test_static_marker PROPERTIES PREFIX "vfkit_primitive_")

# Plugins whose descriptor does not match their file name: the probe `lifetime_probe` in
# vfkit_primitive_renamed_probe.so, and the primitive `kind_probe` in vfkit_robot_kind_probe.so.
set(mismatch_dir "${PROJECT_BINARY_DIR}/test_plugins/mismatch")
foreach(probe renamed_probe kind_probe)
  add_library(test_${probe} MODULE lifetime_probe.cpp)
  target_link_libraries(test_${probe} PRIVATE vfkit::core)
  set_target_properties(test_${probe} PROPERTIES OUTPUT_NAME ${probe} CXX_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY "${mismatch_dir}")
endforeach()
target_compile_definitions(test_renamed_probe PRIVATE VFKIT_PLUGIN_NAME="lifetime_probe")
set_target_properties(test_renamed_probe PROPERTIES PREFIX "vfkit_primitive_")
target_compile_definitions(test_kind_probe PRIVATE VFKIT_PLUGIN_NAME="kind_probe")
set_target_properties(test_kind_probe PROPERTIES PREFIX "vfkit_robot_")

# Fail-safe test doubles: a robot with a NaN Jacobian or failing kinematics past a chosen q, a
# solver that returns any status (or a wrong x) on demand, a primitive that fails or overflows
# past a chosen frame position.
set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/test_plugins/good")
vfkit_add_plugin(nan_arm KIND robot SOURCES nan_arm.cpp NO_INSTALL)
vfkit_add_plugin(scripted_solver KIND solver SOURCES scripted_solver.cpp NO_INSTALL)
vfkit_add_plugin(glitch KIND primitive SOURCES glitch.cpp NO_INSTALL)
unset(VFKIT_PLUGIN_OUTPUT_DIR)

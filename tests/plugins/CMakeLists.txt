# Plugins that exist only for the loader tests. Good ones go to test_plugins/good, the broken
# ones to test_plugins/broken, and the duplicate pair to test_plugins/duplicate_{a,b}: never
# into the real plugin folder, never installed.
set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/test_plugins/good")
vfkit_add_plugin(lifetime_probe KIND primitive SOURCES lifetime_probe.cpp NO_INSTALL)

set(broken_dir "${PROJECT_BINARY_DIR}/test_plugins/broken")
foreach(name wrong_abi no_descriptor malformed_descriptor not_a_plugin unresolved_symbol)
  add_library(test_${name} MODULE ${name}.cpp)
  target_link_libraries(test_${name} PRIVATE vfkit::core)
  set_target_properties(test_${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${broken_dir}")
endforeach()
# Undefined symbols are the point of this one.
target_link_options(test_unresolved_symbol PRIVATE -Wl,--allow-shlib-undefined -Wl,-z,undefs)

foreach(copy a b)
  set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/test_plugins/duplicate_${copy}")
  add_library(duplicate_${copy} MODULE lifetime_probe.cpp)
  target_link_libraries(duplicate_${copy} PRIVATE vfkit::core)
  target_compile_definitions(duplicate_${copy} PRIVATE VFKIT_PLUGIN_NAME="lifetime_probe")
  set_target_properties(duplicate_${copy} PROPERTIES
    PREFIX "vfkit_primitive_" CXX_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY "${VFKIT_PLUGIN_OUTPUT_DIR}")
endforeach()
unset(VFKIT_PLUGIN_OUTPUT_DIR)

# Fail-safe test doubles: a robot with a NaN Jacobian past a chosen q, a solver that returns
# any status (or a wrong x) on demand.
set(VFKIT_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/test_plugins/good")
vfkit_add_plugin(nan_arm KIND robot SOURCES nan_arm.cpp NO_INSTALL)
vfkit_add_plugin(scripted_solver KIND solver SOURCES scripted_solver.cpp NO_INSTALL)
unset(VFKIT_PLUGIN_OUTPUT_DIR)

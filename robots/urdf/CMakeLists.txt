find_package(urdfdom REQUIRED)
if(VFKIT_BUILD_TESTS)
  find_package(orocos_kdl REQUIRED)  # test only: the independent oracle
endif()

vfkit_add_plugin(urdf KIND robot SOURCES urdf.cpp LINK urdfdom::urdfdom_model
                 TEST urdf_test.cpp TEST_LINK vfkit_test_support urdfdom::urdfdom_model
                                              ${orocos_kdl_LIBRARIES})
# The robot descriptions the project ships (with their sources and licences: models/SOURCES.md).
set(VFKIT_URDF_MODELS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/models")
if(TARGET urdf_test)
  target_include_directories(urdf_test PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_compile_definitions(urdf_test PRIVATE VFKIT_URDF_MODELS_DIR="${VFKIT_URDF_MODELS_DIR}")
  # One test checks the Panda's DH table (dh_chain) against its URDF.
  add_dependencies(urdf_test dh_chain)
endif()

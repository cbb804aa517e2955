# vfkit_test_support adds, to vfkit::testing (tests/testing.cmake), the helpers of this tree's
# own tests (built_controller.h, kdl_chain.h), which are not installed.
add_library(vfkit_test_support INTERFACE)
target_include_directories(vfkit_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vfkit_test_support INTERFACE vfkit::testing)

add_subdirectory(plugins)
add_subdirectory(fuzz)

# vfkit_core_test(<name> [LINK ...]): tests/<name>.cpp as a GoogleTest program run by ctest.
function(vfkit_core_test name)
  cmake_parse_arguments(arg "" "" "LINK;DEPENDS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE vfkit::core GTest::gtest_main ${arg_LINK})
  target_compile_definitions(${name} PRIVATE
    VFKIT_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/test_plugins"
    VFKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VFKIT_URDF_MODELS_DIR="${PROJECT_SOURCE_DIR}/robots/urdf/models"
    VFKIT_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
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
vfkit_core_test(fixture_layout_test)
vfkit_core_test(qp_dump_test)
vfkit_core_test(statistics_test LINK vfkit::sim)
# The plugin-facing headers are those core/abi.lock records for kAbiVersion (docs/extending.md).
add_test(NAME abi_check COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/abi_fingerprint.py
                                --check ${PROJECT_SOURCE_DIR}/core/abi.lock)
set_tests_properties(abi_check PROPERTIES LABELS "core")
vfkit_core_test(plugin_registry_test LINK ${CMAKE_DL_LIBS}
  DEPENDS lifetime_probe duplicate_a duplicate_b test_wrong_abi test_no_descriptor
          test_malformed_descriptor test_not_a_plugin test_unresolved_symbol
          test_static_marker test_misnamed_marker test_renamed_probe test_kind_probe glitch)
vfkit_core_test(cli_test LINK nlohmann_json::nlohmann_json
  DEPENDS vfkit qp lsi sqp steady_hand planar_nlink follow_curve port follow_input stay_on_point)
vfkit_core_test(controller_test LINK vfkit_test_support
  DEPENDS planar_nlink stay_on_point follow_input port qp sqp)
vfkit_core_test(fixture_errors_test LINK vfkit_test_support
  DEPENDS planar_nlink stay_on_point move_along_line stay_above_plane follow_input qp)
vfkit_core_test(failsafe_test
  DEPENDS planar_nlink stay_on_point follow_input qp lsi sqp nan_arm scripted_solver glitch)
vfkit_core_test(failsafe_property_test
  DEPENDS planar_nlink steady_hand stay_on_point stay_above_plane follow_input qp lsi sqp ipopt)
set_tests_properties(failsafe_property_test PROPERTIES LABELS "core;property")
# The hard guarantee on the true kinematics, judged with orocos KDL (docs/safety.md).
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
vfkit_core_test(true_kinematics_property_test
  LINK vfkit_test_support urdfdom::urdfdom_model ${orocos_kdl_LIBRARIES}
  DEPENDS urdf qp sqp stay_on_point stay_above_plane move_along_line maintain_direction port
          follow_input)
target_include_directories(true_kinematics_property_test PRIVATE ${orocos_kdl_INCLUDE_DIRS})
set_tests_properties(true_kinematics_property_test PROPERTIES LABELS "core;property")
vfkit_core_test(numerical_robustness_test
  DEPENDS planar_nlink steady_hand stay_on_point follow_input qp lsi sqp)
vfkit_core_test(regularization_test LINK vfkit::sim
  DEPENDS planar_nlink steady_hand urdf stay_on_point stay_above_plane follow_input follow_curve
          port maintain_direction move_along_line rotate_around_line qp lsi)
vfkit_core_test(hostile_files_test
  DEPENDS vfkit planar_nlink stay_on_point stay_above_plane follow_input qp)
vfkit_core_test(primitives_integration_test
  DEPENDS planar_nlink qp ipopt stay_on_point maintain_direction move_along_line rotate_around_line
          stay_above_plane follow_curve port follow_input)
# Soft bands as springs of a declared stiffness, and the feedback wrench (docs/fixture-format.md).
vfkit_core_test(soft_stiffness_test LINK vfkit_test_support
  DEPENDS planar_nlink urdf stay_above_plane port follow_input qp sqp)

vfkit_core_test(fixture_pose_test LINK vfkit::sim vfkit_test_support
  DEPENDS planar_nlink stay_on_point stay_above_plane follow_input qp sqp steady_hand follow_curve port)

# vfkit serve: the protocol, the failure policy, the link over loopback (label `serve`).
vfkit_core_test(protocol_test LINK vfkit_test_support)
vfkit_core_test(serve_session_test LINK vfkit_test_support DEPENDS planar_nlink stay_on_point follow_input qp)
# vfkit view (tools/view): the scene, the server and the exported page; the page itself in
# Chromium (label browser: skipped, exit 77, when Chromium or playwright-core is absent).
if(VFKIT_HAVE_VIEW)
  vfkit_core_test(view_test LINK vfkit_view vfkit::sim vfkit_test_support Boost::headers Threads::Threads
    DEPENDS planar_nlink stay_on_point move_along_line stay_above_plane follow_input qp)
  set(vfkit_browser_dir ${PROJECT_BINARY_DIR}/browser_test)
  add_test(NAME view_browser_run_setup
           COMMAND $<TARGET_FILE:vfkit> run ${PROJECT_SOURCE_DIR}/configs/port_and_path.json
                   --out ${vfkit_browser_dir}/run --force)
  set_tests_properties(view_browser_run_setup PROPERTIES FIXTURES_SETUP vfkit_browser_run
                                                         LABELS "browser")
  add_test(NAME view_browser_test
           COMMAND ${VFKIT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/view_test.mjs run
                   $<TARGET_FILE:vfkit> ${PROJECT_SOURCE_DIR}/configs/port_and_path.json
                   ${vfkit_browser_dir}/run ${PROJECT_SOURCE_DIR}/tools/view/web
                   ${vfkit_browser_dir}/out)
  add_test(NAME view_browser_live_test
           COMMAND ${VFKIT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/view_test.mjs live
                   $<TARGET_FILE:vfkit> ${PROJECT_SOURCE_DIR}/configs/port_and_path.json
                   ${PROJECT_SOURCE_DIR}/tools/serve_scenario.py
                   ${PROJECT_SOURCE_DIR}/tools/view/web ${vfkit_browser_dir}/out_live)
  # A URDF robot with visual geometry, at q0.
  add_test(NAME view_browser_urdf_test
           COMMAND ${VFKIT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/view_test.mjs q0
                   $<TARGET_FILE:vfkit> ${CMAKE_CURRENT_SOURCE_DIR}/data/view/visual_arm.json -
                   ${PROJECT_SOURCE_DIR}/tools/view/web ${vfkit_browser_dir}/out_urdf)
  set_tests_properties(view_browser_test PROPERTIES FIXTURES_REQUIRED vfkit_browser_run)
  set_tests_properties(view_browser_test view_browser_live_test view_browser_urdf_test PROPERTIES
    LABELS "browser" SKIP_RETURN_CODE 77 TIMEOUT 300)
  add_dependencies(view_test qp steady_hand follow_curve port follow_input urdf)
endif()

vfkit_core_test(serve_test LINK vfkit::client vfkit::sim vfkit_test_support
  DEPENDS vfkit steady_hand follow_curve port follow_input qp)
set_tests_properties(protocol_test serve_session_test serve_test PROPERTIES LABELS "serve")
add_test(NAME serve_python_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/serve_python_test.py
                 $<TARGET_FILE:vfkit> ${PROJECT_SOURCE_DIR})
set_tests_properties(serve_python_test PROPERTIES LABELS "serve" TIMEOUT 120)

# Soak: over 10^6 cycles of the port-and-path scenario (label `long`).
vfkit_core_test(soak_test LINK vfkit::sim vfkit_test_support DEPENDS steady_hand follow_curve port follow_input qp)
target_include_directories(soak_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
set_tests_properties(soak_test PROPERTIES LABELS "core;long" TIMEOUT 1200)

# ---- SDK and Python bindings --------------------------------------------------------------------
set(vfkit_sdk_test_python "")
if(VFKIT_HAVE_PYTHON)
  # The interpreter for the tests: the first of the one the module was built for and Debian's
  # that has pytest and numpy, of the same minor version (a pyenv shim may shadow Debian's).
  set(vfkit_pytest_python "")
  foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
    execute_process(COMMAND ${candidate} -c
                      "import sys, numpy, pytest; print('%d.%d' % sys.version_info[:2])"
                    OUTPUT_VARIABLE version OUTPUT_STRIP_TRAILING_WHITESPACE
                    RESULT_VARIABLE failed ERROR_QUIET)
    if(NOT failed AND version VERSION_EQUAL "${VFKIT_PYTHON_VERSION}")
      set(vfkit_pytest_python ${candidate})
      break()
    endif()
  endforeach()
  if(NOT vfkit_pytest_python)
    message(WARNING "vfkit: no Python ${VFKIT_PYTHON_VERSION} with "
                    "pytest and numpy: the python tests will fail (apt install python3-pytest)")
    set(vfkit_pytest_python ${Python3_EXECUTABLE})
  endif()
  # The Python module against `vfkit step` / `plugins` / `validate` on the same inputs.
  add_test(NAME python_test
           COMMAND ${vfkit_pytest_python} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  add_test(NAME python_plot_example
           COMMAND ${vfkit_pytest_python} ${PROJECT_SOURCE_DIR}/docs/examples/plot_run.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/python/arm.json
                   --output ${CMAKE_CURRENT_BINARY_DIR}/plot_run.png)
  set(vfkit_sdk_test_python ${vfkit_pytest_python})
  set_tests_properties(python_test python_plot_example PROPERTIES
    LABELS "python"
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VFKIT_EXECUTABLE=$<TARGET_FILE:vfkit>;MPLBACKEND=Agg")
endif()
# Installs this build into a temporary prefix, builds docs/examples/stay_inside_cylinder and the
# three `vfkit new` skeletons against it alone, and runs them with the installed vfkit (and the
# installed Python module, if built).
add_test(NAME sdk_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sdk/sdk_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${vfkit_sdk_test_python})
set_tests_properties(sdk_test PROPERTIES LABELS "sdk" TIMEOUT 600 RUN_SERIAL TRUE)
# ---- end of SDK and Python bindings ------------------------------------------------------------


# ---- experiments (`vfkit run`): the paper's findings on closed-loop traces -------------------
vfkit_core_test(run_test LINK vfkit::sim vfkit_test_support
  DEPENDS vfkit steady_hand planar_nlink follow_curve port follow_input stay_on_point qp sqp)
set_tests_properties(run_test PROPERTIES LABELS "experiment")
# `vfkit run --plot` and `vfkit plot` on a fixture file with frame and fixture names of its own:
# the figures exist and are not blank. Run with the interpreter vfkit starts for its figures.
add_test(NAME plot_test
         COMMAND ${VFKIT_PLOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py $<TARGET_FILE:vfkit>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/plot_other_names.json
                 ${CMAKE_CURRENT_BINARY_DIR}/plot_test)
set_tests_properties(plot_test PROPERTIES LABELS "experiment;cli" ENVIRONMENT "MPLBACKEND=Agg")
# ---- end of experiments ------------------------------------------------------------------------
if(VFKIT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

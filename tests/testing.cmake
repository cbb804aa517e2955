# vfkit::testing: the checks a plugin's tests share, in tree and installed with the SDK for an
# out-of-tree plugin's tests (docs/extending.md):
#   primitive_checks.h   random frames, central differences of e(dx), the nonlinear gradient
#   robot_checks.h       Jacobians against central differences of the forward kinematics
#   allocation_counter.h counts heap allocations in a scope (the real-time contract)
#   conformance_suite.h  VFKIT_QP_CONFORMANCE: the solver conformance suite (qp_problems.h)
#   maros_meszaros.h     the 20 Maros-Meszaros QPs with certified optima
#   nlp_problems.h       nonlinear-form problems for NLP solvers
# Included by the top level before the plugin folders, whose tests link it (TEST_LINK
# vfkit::testing). Built and installed whenever GoogleTest is found, the library-only build
# included (a plugin's tests need both); without GoogleTest the SDK has no vfkit::testing.
include_guard(GLOBAL)
if(NOT TARGET GTest::gtest)
  if(VFKIT_BUILD_TESTS OR VFKIT_BUILD_BENCHMARKS)
    find_package(GTest REQUIRED)
  else()
    find_package(GTest QUIET)
  endif()
endif()
if(NOT TARGET GTest::gtest)
  message(STATUS "vfkit: GoogleTest not found; no vfkit::testing")
  return()
endif()

set(vfkit_testing_dir ${CMAKE_CURRENT_LIST_DIR})
add_library(vfkit_testing STATIC
  ${vfkit_testing_dir}/support/allocation_counter.cpp
  ${vfkit_testing_dir}/conformance/qp_problems.cpp
  ${vfkit_testing_dir}/conformance/conformance_suite.cpp
  ${vfkit_testing_dir}/conformance/maros_meszaros.cpp)
add_library(vfkit::testing ALIAS vfkit_testing)
set_target_properties(vfkit_testing PROPERTIES EXPORT_NAME testing POSITION_INDEPENDENT_CODE ON)
set(vfkit_testing_headers
  support/allocation_counter.h support/primitive_checks.h support/robot_checks.h
  support/nlp_problems.h conformance/conformance_suite.h conformance/qp_problems.h
  conformance/maros_meszaros.h)
# Included as <vfkit/testing/NAME.h> (as installed) or by bare name (within the suite): the
# build tree gets a vfkit/testing/ folder of copies, refreshed when a header changes.
foreach(header IN LISTS vfkit_testing_headers)
  get_filename_component(name ${header} NAME)
  configure_file(${vfkit_testing_dir}/${header}
                 ${PROJECT_BINARY_DIR}/testing_include/vfkit/testing/${name} COPYONLY)
  list(APPEND vfkit_testing_installed ${vfkit_testing_dir}/${header})
endforeach()
target_include_directories(vfkit_testing
  PUBLIC $<BUILD_INTERFACE:${vfkit_testing_dir}/support>
         $<BUILD_INTERFACE:${vfkit_testing_dir}/conformance>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/testing_include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/vfkit/testing>)
# The Maros-Meszaros problems are read from the source tree, else from the installed copy.
target_compile_definitions(vfkit_testing PRIVATE
  VFKIT_MAROS_MESZAROS_DIR="${PROJECT_SOURCE_DIR}/tests/data/maros_meszaros"
  VFKIT_MAROS_MESZAROS_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/vfkit/maros_meszaros")
target_link_libraries(vfkit_testing PUBLIC vfkit::core GTest::gtest ${CMAKE_DL_LIBS})

install(TARGETS vfkit_testing EXPORT vfkitTestingTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${vfkit_testing_installed} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vfkit/testing)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/tests/data/maros_meszaros
        DESTINATION ${CMAKE_INSTALL_DATADIR}/vfkit)
install(EXPORT vfkitTestingTargets NAMESPACE vfkit::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vfkit)

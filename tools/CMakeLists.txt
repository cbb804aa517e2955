if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 the vfkit module is built for")
endif()
add_subdirectory(view)
set(VFKIT_HAVE_VIEW ${VFKIT_HAVE_VIEW} PARENT_SCOPE)
file(GLOB VFKIT_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/vfkit/*.cpp")
if(NOT VFKIT_HAVE_VIEW)
  list(REMOVE_ITEM VFKIT_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/vfkit/view_command.cpp)
endif()
add_executable(vfkit ${VFKIT_CLI_SOURCES})
target_link_libraries(vfkit PRIVATE vfkit::core vfkit::sim vfkit::client spdlog::spdlog)
if(VFKIT_HAVE_VIEW)
  target_link_libraries(vfkit PRIVATE vfkit_view)
  target_compile_definitions(vfkit PRIVATE VFKIT_WITH_VIEW=1)
endif()
# The interpreter `vfkit plot` and `vfkit bench --plot` start: Debian's, whose matplotlib
# tools/install_deps.sh installs, whatever python3 comes first on PATH.
set(VFKIT_PLOT_PYTHON "/usr/bin/python3" CACHE FILEPATH
    "Python 3 with matplotlib that vfkit starts for its figures")
target_compile_definitions(vfkit PRIVATE VFKIT_VERSION="${PROJECT_VERSION}"
                                         VFKIT_PYTHON="${VFKIT_PLOT_PYTHON}")
install(TARGETS vfkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Scripts the program calls, beside it in the same relative place in build and install trees.
foreach(script plot_bench.py plot_run.py)
  configure_file(${script} ${PROJECT_BINARY_DIR}/share/vfkit/${script} COPYONLY)
  install(PROGRAMS ${script} DESTINATION ${CMAKE_INSTALL_DATADIR}/vfkit)
endforeach()
# Python bindings (tools/python), when pybind11 and the Python headers are installed.
option(VFKIT_BUILD_PYTHON "Build the Python module when pybind11 is found" ON)
# The module is built for Debian's Python 3 (the one whose numpy and pybind11
# tools/install_deps.sh installs), not for whatever python3 comes first on PATH; name another
# with -DPython3_EXECUTABLE=/path/to/python3 (set above, for vfkit view's build too).
if(VFKIT_BUILD_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module)
endif()
if(VFKIT_BUILD_PYTHON AND Python3_FOUND)
  find_package(pybind11 CONFIG)
endif()
if(pybind11_FOUND)
  add_subdirectory(python)
else()
  message(STATUS "vfkit: pybind11 or the Python headers not found; no Python module")
endif()
set(VFKIT_HAVE_PYTHON ${pybind11_FOUND} PARENT_SCOPE)
set(VFKIT_PYTHON_VERSION "${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}" PARENT_SCOPE)

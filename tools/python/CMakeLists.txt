# The `vfkit` Python module (pybind11), built when pybind11 and the Python headers are found.
# Output: <build>/python/vfkit*.so (PYTHONPATH=<build>/python); installed in
# <prefix>/lib/python3/dist-packages (Debian's path for python3 modules of any minor version).
set(VFKIT_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages"
    CACHE STRING "Where `cmake --install` puts the vfkit Python module, relative to the prefix")

file(RELATIVE_PATH python_to_lib "/p/${VFKIT_PYTHON_INSTALL_DIR}" "/p/${CMAKE_INSTALL_LIBDIR}")

pybind11_add_module(vfkit_python MODULE vfkit_python.cpp)
target_link_libraries(vfkit_python PRIVATE vfkit::core vfkit::sim)
target_compile_definitions(vfkit_python PRIVATE VFKIT_VERSION="${PROJECT_VERSION}")
set_target_properties(vfkit_python PROPERTIES
  OUTPUT_NAME vfkit
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python"
  BUILD_RPATH "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}"
  INSTALL_RPATH "$ORIGIN/${python_to_lib}")
install(TARGETS vfkit_python LIBRARY DESTINATION "${VFKIT_PYTHON_INSTALL_DIR}" COMPONENT python)

file(GLOB VFKIT_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(vfkit_core SHARED ${VFKIT_CORE_SOURCES})
add_library(vfkit::core ALIAS vfkit_core)
set_target_properties(vfkit_core PROPERTIES
  OUTPUT_NAME vfkit_core
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME core)
target_include_directories(vfkit_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(vfkit_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Boost::headers
  PRIVATE Boost::filesystem spdlog::spdlog ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_definitions(vfkit_core PRIVATE VFKIT_VERSION="${PROJECT_VERSION}")
# The public headers are C++20 (designated initialisers, concepts): consumers need it too.
target_compile_features(vfkit_core PUBLIC cxx_std_20)

install(TARGETS vfkit_core EXPORT vfkitTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vfkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The CMake package: find_package(vfkit CONFIG) gives vfkit::core and vfkit_add_plugin().
include(CMakePackageConfigHelpers)
set(VFKIT_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/vfkit")
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/vfkit/sdk/plugin.h" abi_line
     REGEX "kAbiVersion = [0-9]+;")
string(REGEX MATCH "[0-9]+" VFKIT_ABI_VERSION "${abi_line}")
configure_package_config_file(cmake/vfkitConfig.cmake.in
  "${PROJECT_BINARY_DIR}/cmake/vfkitConfig.cmake"
  INSTALL_DESTINATION "${VFKIT_CMAKE_DIR}"
  PATH_VARS VFKIT_PLUGIN_SUBDIR CMAKE_INSTALL_BINDIR CMAKE_INSTALL_LIBDIR)
# Plugins of another minor version may see a different ABI; SameMinorVersion while 0.x.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/cmake/vfkitConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(EXPORT vfkitTargets NAMESPACE vfkit:: DESTINATION "${VFKIT_CMAKE_DIR}")
install(FILES "${PROJECT_BINARY_DIR}/cmake/vfkitConfig.cmake"
              "${PROJECT_BINARY_DIR}/cmake/vfkitConfigVersion.cmake"
              "${CMAKE_CURRENT_SOURCE_DIR}/cmake/vfkit_add_plugin.cmake"
        DESTINATION "${VFKIT_CMAKE_DIR}")

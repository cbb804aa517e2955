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

install(TARGETS vfkit_core EXPORT vfkitTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vfkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

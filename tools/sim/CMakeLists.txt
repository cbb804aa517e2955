# vfkit::sim: the closed-loop simulation harness of `vfkit run` (a scenario of a simulated
# user, the trace, the statistics) on top of vfkit::core, installed with the SDK. The core,
# which runs in a robot's loop, knows nothing of it.
add_library(vfkit_sim SHARED src/runner.cpp)
add_library(vfkit::sim ALIAS vfkit_sim)
set_target_properties(vfkit_sim PROPERTIES
  OUTPUT_NAME vfkit_sim
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME sim)
target_include_directories(vfkit_sim
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vfkit_sim PUBLIC vfkit::core)

install(TARGETS vfkit_sim EXPORT vfkitTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vfkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

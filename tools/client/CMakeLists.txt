# vfkit::client: the robot side of `vfkit serve` (docs/serve.md), installed with the SDK. It
# uses the protocol codec and the UDP socket of the core.
add_library(vfkit_client SHARED src/client.cpp)
add_library(vfkit::client ALIAS vfkit_client)
set_target_properties(vfkit_client PROPERTIES
  OUTPUT_NAME vfkit_client
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME client)
target_include_directories(vfkit_client
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vfkit_client PUBLIC vfkit::core)

install(TARGETS vfkit_client EXPORT vfkitTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vfkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The Python client (standard library only) and its example, for robots driven from Python.
install(FILES python/vfkit_client.py python/example.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/vfkit/python)

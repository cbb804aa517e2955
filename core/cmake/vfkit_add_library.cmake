# vfkit_add_library(<name> SOURCES ... [LINK ...]): one of the SDK's shared libraries beside the
# core (vfkit::client, vfkit::sim): libvfkit_<name>.so, versioned like the core, its headers in
# <folder>/include/vfkit, exported and installed as vfkit::<name> with them.
function(vfkit_add_library name)
  cmake_parse_arguments(arg "" "" "SOURCES;LINK" ${ARGN})
  set(target vfkit_${name})
  add_library(${target} SHARED ${arg_SOURCES})
  add_library(vfkit::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${target}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    EXPORT_NAME ${name})
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC vfkit::core ${arg_LINK})
  install(TARGETS ${target} EXPORT vfkitTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/vfkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

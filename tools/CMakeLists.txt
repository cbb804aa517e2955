file(GLOB VFKIT_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/vfkit/*.cpp")
add_executable(vfkit ${VFKIT_CLI_SOURCES})
target_link_libraries(vfkit PRIVATE vfkit::core spdlog::spdlog)
target_compile_definitions(vfkit PRIVATE VFKIT_VERSION="${PROJECT_VERSION}")
install(TARGETS vfkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Scripts the program calls, beside it in the same relative place in build and install trees.
foreach(script plot_bench.py)
  configure_file(${script} ${PROJECT_BINARY_DIR}/share/vfkit/${script} COPYONLY)
  install(PROGRAMS ${script} DESTINATION ${CMAKE_INSTALL_DATADIR}/vfkit)
endforeach()

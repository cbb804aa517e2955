vfkit_add_plugin(follow_curve KIND primitive SOURCES follow_curve.cpp curves.cpp
                 TEST follow_curve_test.cpp curves.cpp TEST_LINK vfkit_test_support)

# Per-cycle cost of every primitive plugin (tests/bench/primitive_bench.cpp).
if(VFKIT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(primitive_bench ${PROJECT_SOURCE_DIR}/tests/bench/primitive_bench.cpp)
  target_link_libraries(primitive_bench PRIVATE vfkit::core benchmark::benchmark)
  add_dependencies(primitive_bench stay_on_point maintain_direction move_along_line
                   rotate_around_line stay_above_plane port follow_input follow_curve)
endif()

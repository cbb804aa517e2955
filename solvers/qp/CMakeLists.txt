include(${PROJECT_SOURCE_DIR}/tests/conformance/conformance.cmake)

vfkit_add_plugin(qp KIND solver
  SOURCES qp.cpp dual_active_set.cpp
  TEST qp_test.cpp dual_active_set.cpp
  TEST_LINK vfkit_conformance vfkit_test_support)

if(VFKIT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(qp_bench ${PROJECT_SOURCE_DIR}/tests/bench/qp_bench.cpp)
  target_link_libraries(qp_bench PRIVATE vfkit_conformance benchmark::benchmark)
  add_dependencies(qp_bench qp)
  if(TARGET lsi)
    add_dependencies(qp_bench lsi)
  endif()
endif()

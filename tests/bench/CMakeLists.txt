# Every Google Benchmark program (docs/benchmarks.md says what each measures and how to run it).
# The plugins they load are built first; the solver benches draw their problems from the
# conformance suite (tests/conformance).
find_package(benchmark REQUIRED)

# A whole control cycle (Controller::step) on the port-and-path fixtures.
add_executable(cycle_bench cycle_bench.cpp)
target_link_libraries(cycle_bench PRIVATE vfkit::core vfkit::sim benchmark::benchmark)
target_compile_definitions(cycle_bench PRIVATE VFKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cycle_bench qp sqp steady_hand follow_curve follow_input port)

# qp (and lsi) on the control loop's problems, the Maros-Meszaros set and the peers' dumps.
add_executable(qp_bench qp_bench.cpp)
target_link_libraries(qp_bench PRIVATE vfkit::testing vfkit::sim benchmark::benchmark)
add_dependencies(qp_bench qp)
if(TARGET lsi)
  add_dependencies(qp_bench lsi)
endif()

# The nonlinear-form solvers (sqp and ipopt).
add_executable(nlp_bench nlp_bench.cpp)
target_link_libraries(nlp_bench PRIVATE vfkit::testing vfkit::sim benchmark::benchmark)
add_dependencies(nlp_bench sqp)
if(TARGET ipopt)
  add_dependencies(nlp_bench ipopt)
endif()

# Per-cycle cost of every primitive plugin.
add_executable(primitive_bench primitive_bench.cpp)
target_link_libraries(primitive_bench PRIVATE vfkit::core benchmark::benchmark)
add_dependencies(primitive_bench stay_on_point maintain_direction move_along_line
                 rotate_around_line stay_above_plane port follow_input follow_curve)

# FK + one Jacobian of 7-DoF chains (Panda URDF, steady_hand, dh_chain), through the plugins.
add_executable(robot_bench robot_bench.cpp)
target_link_libraries(robot_bench PRIVATE vfkit::core benchmark::benchmark)
target_compile_definitions(robot_bench
                           PRIVATE VFKIT_URDF_MODELS_DIR="${PROJECT_SOURCE_DIR}/robots/urdf/models")
add_dependencies(robot_bench urdf steady_hand dh_chain)

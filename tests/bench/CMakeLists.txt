# A whole control cycle (Controller::step) on the port-and-path fixtures (issue 5's cycle target).
# The other bench programs live beside the plugins they measure (qp_bench in solvers/qp,
# nlp_bench in solvers/sqp, robot_bench in robots/urdf, primitive_bench in plugins/follow_curve).
find_package(benchmark REQUIRED)
add_executable(cycle_bench cycle_bench.cpp)
target_link_libraries(cycle_bench PRIVATE vfkit::core vfkit::sim benchmark::benchmark)
target_compile_definitions(cycle_bench PRIVATE VFKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cycle_bench qp sqp steady_hand follow_curve follow_input port)

# A robot driver outside the vfkit tree: a kinematic robot talking to `vfkit serve` through the
# installed vfkit::client (docs/serve.md).
cmake_minimum_required(VERSION 3.25)
project(serve_client LANGUAGES CXX)
find_package(vfkit CONFIG REQUIRED)
add_executable(kinematic_robot kinematic_robot.cpp)
target_link_libraries(kinematic_robot PRIVATE vfkit::client)

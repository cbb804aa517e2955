# In the vfkit tree (copied to plugins/stay_inside_cylinder/) the top level has already
# included vfkit_add_plugin; on its own it builds against an installed vfkit:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<vfkit prefix> && cmake --build build && ctest --test-dir build
if(NOT COMMAND vfkit_add_plugin)
  cmake_minimum_required(VERSION 3.25)
  project(stay_inside_cylinder VERSION 0.1.0 LANGUAGES CXX)
  find_package(vfkit 0.1 CONFIG REQUIRED)
  enable_testing()
endif()

vfkit_add_plugin(stay_inside_cylinder KIND primitive SOURCES stay_inside_cylinder.cpp
                 TEST stay_inside_cylinder_test.cpp)

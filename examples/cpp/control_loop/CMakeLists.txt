# A robot-side program: runs a policy bundle in a control loop with fist::runtime alone (no
# libtorch, MuJoCo or HDF5). Build against an installed fist:
#   cmake -S examples/cpp/control_loop -B build-example -DCMAKE_PREFIX_PATH=<fist's prefix>
cmake_minimum_required(VERSION 3.20)
project(fist_control_loop_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(fist 0.1 REQUIRED COMPONENTS runtime)
add_executable(control_loop control_loop.cpp)
target_link_libraries(control_loop PRIVATE fist::runtime)

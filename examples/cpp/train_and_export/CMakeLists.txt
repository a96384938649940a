# Training from C++ with the whole library (fist::fist): PointMaze data, skills, fine-tuning, the
# distance, a policy bundle, and episodes recorded for the control_loop example. Build against an
# installed fist:
#   cmake -S examples/cpp/train_and_export -B build-train -DCMAKE_PREFIX_PATH=<fist's prefix>
cmake_minimum_required(VERSION 3.20)
project(fist_train_and_export_example LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(fist 0.1 REQUIRED)
add_executable(train_and_export train_and_export.cpp)
target_link_libraries(train_and_export PRIVATE fist::fist)

cmake_minimum_required(VERSION 3.20)
project(fist VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FIST_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FIST_BUILD_BENCHMARKS "Build the benchmarks" ON)

find_package(Torch REQUIRED)
find_package(mujoco REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(nlohmann_json 3 REQUIRED)

# One static library per layer, lowest first; each links only the layers below it, and
# cmake/check_layers.cmake fails the build when a file includes a header from a layer above its own.
set(FIST_LAYERS common data envs models training agents evaluation experiments tasks cli)
file(GLOB_RECURSE FIST_ALL_SOURCES CONFIGURE_DEPENDS src/fist/*.cpp src/fist/*.h)
set(FIST_LAYER_STAMP ${CMAKE_BINARY_DIR}/check_layers.stamp)
add_custom_command(
  OUTPUT ${FIST_LAYER_STAMP}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}/src -DSTAMP=${FIST_LAYER_STAMP}
          -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake
  DEPENDS ${FIST_ALL_SOURCES} ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the include layering")
add_custom_target(fist_check_layers DEPENDS ${FIST_LAYER_STAMP})

# fist_<layer>: the .cpp files under src/fist/<layer>/ (tests and the executable's main excluded).
function(fist_layer layer)
  cmake_parse_arguments(L "TORCH" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS src/fist/${layer}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "_test\\.cpp$")
  list(FILTER sources EXCLUDE REGEX "src/fist/cli/main\\.cpp$")
  if(sources)
    add_library(fist_${layer} STATIC ${sources})
    target_include_directories(fist_${layer} PUBLIC src)
    # -Wno-psabi: the AVX kernels pass 32-byte vectors between inline helpers; no ABI boundary is crossed.
    target_compile_options(fist_${layer} PRIVATE -Wall -Wextra -Wno-psabi)
    target_link_libraries(fist_${layer} PUBLIC ${L_DEPS})
    add_dependencies(fist_${layer} fist_check_layers)
    # Torch headers are heavy: precompiled once (in fist_models) and reused by the layers that use torch.
    if(L_TORCH)
      if(layer STREQUAL "models")
        target_precompile_headers(fist_models PRIVATE <torch/torch.h>)
      else()
        target_precompile_headers(fist_${layer} REUSE_FROM fist_models)
      endif()
    endif()
  else()
    add_library(fist_${layer} INTERFACE)
    target_include_directories(fist_${layer} INTERFACE src)
    target_link_libraries(fist_${layer} INTERFACE ${L_DEPS})
  endif()
endfunction()

fist_layer(common DEPS nlohmann_json::nlohmann_json)
fist_layer(data DEPS fist_common hdf5::hdf5)
fist_layer(envs DEPS fist_common)
fist_layer(models TORCH DEPS fist_common ${TORCH_LIBRARIES})
fist_layer(training TORCH DEPS fist_data fist_models)
fist_layer(agents TORCH DEPS fist_training)
fist_layer(evaluation DEPS fist_envs fist_agents PkgConfig::CAIRO)
fist_layer(experiments TORCH DEPS fist_evaluation)
fist_layer(tasks TORCH DEPS fist_experiments mujoco::mujoco PkgConfig::CAIRO)
fist_layer(cli DEPS fist_tasks)

add_executable(fist src/fist/cli/main.cpp)
target_link_libraries(fist PRIVATE fist_cli)

if(FIST_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE FIST_TEST_SOURCES CONFIGURE_DEPENDS src/fist/*_test.cpp)
  add_executable(fist_tests ${FIST_TEST_SOURCES})
  target_link_libraries(fist_tests PRIVATE fist_cli GTest::gtest GTest::gtest_main)
  target_compile_definitions(fist_tests PRIVATE FIST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # Tests that use torch share the library's precompiled torch header.
  target_precompile_headers(fist_tests REUSE_FROM fist_models)
  include(GoogleTest)
  gtest_discover_tests(fist_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

if(FIST_BUILD_BENCHMARKS)
  file(GLOB FIST_BENCH_SOURCES CONFIGURE_DEPENDS benchmarks/*.cpp)
  if(FIST_BENCH_SOURCES)
    add_executable(fist_bench ${FIST_BENCH_SOURCES})
    target_link_libraries(fist_bench PRIVATE fist_cli)
  endif()
endif()

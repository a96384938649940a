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
option(FIST_BUILD_PYTHON "Build the Python module (pybind11 and NumPy, into build/python)" ON)
if(FIST_BUILD_PYTHON)
  # The layers' static libraries are linked into the module, a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Torch REQUIRED)
find_package(mujoco REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(nlohmann_json 3 REQUIRED)
include(GNUInstallDirs)

# One static library per layer, lowest first; each links only the layers below it, and
# cmake/check_layers.cmake fails the build when a file includes a header from a layer above its own.
file(GLOB_RECURSE FIST_ALL_SOURCES CONFIGURE_DEPENDS src/fist/*.cpp src/fist/*.h)
set(FIST_LAYER_STAMP ${PROJECT_BINARY_DIR}/check_layers.stamp)
add_custom_command(
  OUTPUT ${FIST_LAYER_STAMP}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/src -DSTAMP=${FIST_LAYER_STAMP}
          -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  DEPENDS ${FIST_ALL_SOURCES} ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the include layering")
add_custom_target(fist_check_layers DEPENDS ${FIST_LAYER_STAMP})

# Whether a file includes torch, directly or through the project's headers: only those files get
# the precompiled torch header, since loading it costs a file about 9 s even when unused.
function(fist_uses_torch file out)
  get_property(known GLOBAL PROPERTY "FIST_TORCH_${file}" SET)
  if(known)
    get_property(result GLOBAL PROPERTY "FIST_TORCH_${file}")
    set(${out} ${result} PARENT_SCOPE)
    return()
  endif()
  set_property(GLOBAL PROPERTY "FIST_TORCH_${file}" OFF)  # guards against include loops
  set(result OFF)
  file(STRINGS "${file}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](torch/|ATen/|c10/|fist/)")
  foreach(line ${includes})
    if(line MATCHES "<(torch|ATen|c10)/")
      set(result ON)
      break()
    endif()
    string(REGEX MATCH "\"(fist/[^\"]+)\"" _ "${line}")
    set(header "${PROJECT_SOURCE_DIR}/src/${CMAKE_MATCH_1}")
    if(EXISTS "${header}")
      fist_uses_torch("${header}" header_uses)
      if(header_uses)
        set(result ON)
        break()
      endif()
    endif()
  endforeach()
  set_property(GLOBAL PROPERTY "FIST_TORCH_${file}" ${result})
  set(${out} ${result} PARENT_SCOPE)
endfunction()

# Gives the torch files of `target` the precompiled header (built in fist_models), the others none.
function(fist_torch_pch target)
  get_target_property(sources ${target} SOURCES)
  set(any OFF)
  foreach(src ${sources})
    get_filename_component(path "${src}" ABSOLUTE)
    fist_uses_torch("${path}" uses)
    if(uses)
      set(any ON)
    else()
      set_source_files_properties(${src} TARGET_DIRECTORY ${target} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endif()
  endforeach()
  if(any AND NOT target STREQUAL "fist_models")
    target_precompile_headers(${target} REUSE_FROM fist_models)
    # The header was compiled as position-independent library code; an executable that reuses it
    # must compile the same way (-fPIC, not -fPIE), or GCC rejects the header.
    get_target_property(type ${target} TYPE)
    if(CMAKE_POSITION_INDEPENDENT_CODE AND type STREQUAL "EXECUTABLE")
      set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
      target_compile_options(${target} PRIVATE -fPIC)
    endif()
  endif()
endfunction()

# fist_<layer>: the .cpp files under src/fist/<layer>/ (tests and the executable's main excluded).
# A task's commands (tasks/<name>/<name>_commands.cpp) sit beside the task, in the cli layer.
function(fist_layer layer)
  cmake_parse_arguments(L "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS src/fist/${layer}/*.cpp)
  if(layer STREQUAL "cli")
    file(GLOB task_commands CONFIGURE_DEPENDS src/fist/tasks/*/*_commands.cpp)
    list(APPEND sources ${task_commands})
  elseif(layer STREQUAL "tasks")
    list(FILTER sources EXCLUDE REGEX "src/fist/tasks/[^/]+/[^/]+_commands\\.cpp$")
  endif()
  list(FILTER sources EXCLUDE REGEX "_test\\.cpp$")
  list(FILTER sources EXCLUDE REGEX "src/fist/cli/main\\.cpp$")
  if(sources)
    add_library(fist_${layer} STATIC ${sources})
    target_include_directories(fist_${layer} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    # -Wno-psabi: the AVX kernels pass 32-byte vectors between inline helpers; no ABI boundary is crossed.
    target_compile_options(fist_${layer} PRIVATE -Wall -Wextra -Wno-psabi)
    target_link_libraries(fist_${layer} PUBLIC ${L_DEPS})
    add_dependencies(fist_${layer} fist_check_layers)
    if(layer STREQUAL "models")
      target_precompile_headers(fist_models PRIVATE <torch/torch.h>)
    endif()
    fist_torch_pch(fist_${layer})
  else()
    add_library(fist_${layer} INTERFACE)
    target_include_directories(fist_${layer} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                       $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(fist_${layer} INTERFACE ${L_DEPS})
  endif()
endfunction()

# The JSON parser is header-only: built against here, never a link dependency of what is installed.
fist_layer(common DEPS $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# The source's version, regenerated at every build (a commit changes it without reconfiguring).
set(FIST_SOURCE_VERSION_FILE ${PROJECT_BINARY_DIR}/generated/source_version.cpp)
add_custom_target(fist_source_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DRELEASE=${PROJECT_VERSION}
          -DOUT=${FIST_SOURCE_VERSION_FILE} -P ${PROJECT_SOURCE_DIR}/cmake/source_version.cmake
  BYPRODUCTS ${FIST_SOURCE_VERSION_FILE}
  COMMENT "Recording the source version")
target_sources(fist_common PRIVATE ${FIST_SOURCE_VERSION_FILE})
set_source_files_properties(${FIST_SOURCE_VERSION_FILE} TARGET_DIRECTORY fist_common PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
add_dependencies(fist_common fist_source_version)
target_compile_definitions(fist_common PRIVATE FIST_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
target_link_libraries(fist_common PUBLIC ${CMAKE_DL_LIBS})
fist_layer(runtime DEPS fist_common)
# The runtime's public header (include/fist/runtime.h): the API a control loop builds against.
target_include_directories(fist_runtime PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_compile_definitions(fist_runtime PRIVATE FIST_RELEASE_VERSION="${PROJECT_VERSION}")
fist_layer(data DEPS fist_common hdf5::hdf5)
fist_layer(envs DEPS fist_common mujoco::mujoco PkgConfig::OSMESA)
fist_layer(models DEPS fist_common ${TORCH_LIBRARIES})
fist_layer(training DEPS fist_data fist_models)
fist_layer(agents DEPS fist_runtime fist_training)
fist_layer(evaluation DEPS fist_envs fist_agents PkgConfig::CAIRO)
fist_layer(experiments DEPS fist_evaluation)
fist_layer(tasks DEPS fist_experiments mujoco::mujoco PkgConfig::CAIRO PkgConfig::OSMESA)
fist_layer(cli DEPS fist_tasks)
# The Python module is the layer above the command line (its sources are built as the module).
set(FIST_PYTHON_DIR ${PROJECT_SOURCE_DIR}/src/fist/python)

add_executable(fist src/fist/cli/main.cpp)
target_link_libraries(fist PRIVATE fist_cli)

if(FIST_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE FIST_TEST_SOURCES CONFIGURE_DEPENDS src/fist/*_test.cpp)
  add_executable(fist_tests ${FIST_TEST_SOURCES})
  target_link_libraries(fist_tests PRIVATE fist_cli GTest::gtest GTest::gtest_main)
  target_compile_definitions(fist_tests PRIVATE FIST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Tests that use torch share the library's precompiled torch header.
  fist_torch_pch(fist_tests)
  include(GoogleTest)
  gtest_discover_tests(fist_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

if(FIST_BUILD_BENCHMARKS)
  file(GLOB FIST_BENCH_SOURCES CONFIGURE_DEPENDS benchmarks/*.cpp)
  if(FIST_BENCH_SOURCES)
    add_executable(fist_bench ${FIST_BENCH_SOURCES})
    target_link_libraries(fist_bench PRIVATE fist_cli)
    fist_torch_pch(fist_bench)
  endif()
endif()

if(FIST_BUILD_PYTHON)
  # Debian's interpreter, which has NumPy (and PyTorch for the model-format tests), unless given.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  file(GLOB FIST_PYTHON_SOURCES CONFIGURE_DEPENDS src/fist/python/*.cpp)
  # NO_EXTRAS: no link-time optimisation, which would add minutes on 2 cores for a binding layer.
  pybind11_add_module(fist_python MODULE NO_EXTRAS ${FIST_PYTHON_SOURCES})
  # The package build/python/fist/: the compiled module (_fist) and the Python files beside it
  # (src/fist/python/package/), copied at every build.
  set_target_properties(fist_python PROPERTIES OUTPUT_NAME _fist LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/fist)
  file(GLOB FIST_PYTHON_PACKAGE_FILES CONFIGURE_DEPENDS src/fist/python/package/*.py)
  set(FIST_PYTHON_PACKAGE_COPIES "")
  foreach(py ${FIST_PYTHON_PACKAGE_FILES})
    get_filename_component(name ${py} NAME)
    add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/fist/${name}
                       COMMAND ${CMAKE_COMMAND} -E copy ${py} ${PROJECT_BINARY_DIR}/python/fist/${name}
                       DEPENDS ${py} COMMENT "Copying ${name} into the Python package")
    list(APPEND FIST_PYTHON_PACKAGE_COPIES ${PROJECT_BINARY_DIR}/python/fist/${name})
  endforeach()
  add_custom_target(fist_python_package ALL DEPENDS ${FIST_PYTHON_PACKAGE_COPIES})
  add_dependencies(fist_python fist_python_package)
  target_compile_options(fist_python PRIVATE -Wall -Wextra)
  target_link_libraries(fist_python PRIVATE fist_cli)
  add_dependencies(fist_python fist_check_layers)
  if(FIST_BUILD_TESTS)
    # The Python tests (pytest), beside the bindings they test.
    add_test(NAME python_module
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${FIST_PYTHON_DIR})
    # Training in processes: data-parallel runs of several `fist` processes on loopback, and
    # checkpoints under a full disk.
    add_test(NAME training_processes
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/src/fist/training)
    # `fist reproduce --jobs`, seeds in worker processes.
    add_test(NAME reproduce_jobs
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/src/fist/experiments)
    # Installed into a temporary prefix and built against as an outside project would (the examples).
    add_test(NAME install_and_examples COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-install.sh ${PROJECT_BINARY_DIR})
    set_tests_properties(install_and_examples PROPERTIES TIMEOUT 600 COST 900)
    # COST: the longest tests start first, so that they do not finish a parallel run alone.
    set_tests_properties(python_module training_processes reproduce_jobs PROPERTIES TIMEOUT 600 COST 1000
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;FIST_EXECUTABLE=$<TARGET_FILE:fist>;FIST_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endif()

# Installation (docs/cpp.md): the executable, the layers' static libraries and public headers, the
# Python module, and a CMake package. find_package(fist) gives fist::runtime (the torch-free policy
# runtime: fist/runtime.h) and fist::fist (the whole library, for training from C++);
# find_package(fist COMPONENTS runtime) asks for the runtime alone, and so needs no libtorch,
# MuJoCo or HDF5 on the machine that builds against it.
include(CMakePackageConfigHelpers)
add_library(fist_library INTERFACE)
target_link_libraries(fist_library INTERFACE fist_cli $<INSTALL_INTERFACE:nlohmann_json::nlohmann_json>)
set_target_properties(fist_library PROPERTIES EXPORT_NAME fist)
# The same names for a project that takes fist in with add_subdirectory instead of find_package.
add_library(fist::runtime ALIAS fist_runtime)
add_library(fist::fist ALIAS fist_library)
set(FIST_FULL_LAYERS data envs models training agents evaluation experiments tasks cli)
foreach(layer common runtime ${FIST_FULL_LAYERS})
  set_target_properties(fist_${layer} PROPERTIES EXPORT_NAME ${layer})
endforeach()
list(TRANSFORM FIST_FULL_LAYERS PREPEND fist_ OUTPUT_VARIABLE FIST_FULL_TARGETS)
install(TARGETS fist RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS fist_common fist_runtime EXPORT fistRuntimeTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS ${FIST_FULL_TARGETS} fist_library EXPORT fistTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(FIST_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/fist)
install(EXPORT fistRuntimeTargets NAMESPACE fist:: DESTINATION ${FIST_CMAKE_DIR})
install(EXPORT fistTargets NAMESPACE fist:: DESTINATION ${FIST_CMAKE_DIR})
install(DIRECTORY src/fist DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h" PATTERN "*test_support.h" EXCLUDE PATTERN "python" EXCLUDE)
install(FILES include/fist/runtime.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fist)
install(FILES LICENSE CHANGELOG.md README.md docs/cpp.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
configure_package_config_file(cmake/fistConfig.cmake.in ${PROJECT_BINARY_DIR}/fistConfig.cmake
                              INSTALL_DESTINATION ${FIST_CMAKE_DIR})
# 0.x: a new minor release may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fistConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fistConfig.cmake ${PROJECT_BINARY_DIR}/fistConfigVersion.cmake
        DESTINATION ${FIST_CMAKE_DIR})
if(FIST_BUILD_PYTHON)
  # Where Debian's python3 looks under /usr/local (and /usr); under another prefix, add this folder
  # to PYTHONPATH.
  set(FIST_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
      CACHE STRING "where the Python module is installed, relative to the prefix")
  install(TARGETS fist_python LIBRARY DESTINATION ${FIST_PYTHON_INSTALL_DIR}/fist)
  install(FILES ${FIST_PYTHON_PACKAGE_FILES} DESTINATION ${FIST_PYTHON_INSTALL_DIR}/fist)
endif()

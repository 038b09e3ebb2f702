cmake_minimum_required(VERSION 3.25)
project(thermoform VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Computational thermoforming toolchain and thermoformer controller")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every executable lands in build/bin, every library in build/lib.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TF_BUILD_BENCH "Build the benchmarks in bench/" ON)
# The controller alone (hal/, firmware/, hil_mocks/ and their tests): the board build, e.g.
# cmake -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake (which turns it on).
option(TF_CONTROLLER_ONLY "Build only the controller (hal, firmware, hil_mocks) and its tests" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(TfDependencies)
include(TfCompileOptions)

configure_file(cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/tf/version.hpp @ONLY)
add_library(tf_version INTERFACE)
target_include_directories(tf_version INTERFACE ${CMAKE_BINARY_DIR}/generated)

# Dependency direction (docs/architecture.md): host -> {sim, vision, hal}, vision -> sim,
# firmware -> hal, hil_mocks -> hal. Nothing includes host/.
if(NOT TF_CONTROLLER_ONLY)
  add_subdirectory(sim)
  add_subdirectory(vision)
endif()
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(hil_mocks)
if(NOT TF_CONTROLLER_ONLY)
  add_subdirectory(host)
endif()

if(TF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TF_BUILD_BENCH AND NOT TF_CONTROLLER_ONLY AND EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

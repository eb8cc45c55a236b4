cmake_minimum_required(VERSION 3.22)
# C is declared too: PCL's config pulls VTK, whose MPI lookup needs a C compiler.
project(dimkit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The static libraries go into libdimkit_commands.so too (apps/CMakeLists.txt).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# A binary depends only on the shared libraries it calls: PCL's and GDAL's lists name dozens
# that dimkit never touches, and each costs start-up time (docs/development.md, "Start-up").
string(APPEND CMAKE_EXE_LINKER_FLAGS " -Wl,--as-needed")
string(APPEND CMAKE_SHARED_LINKER_FLAGS " -Wl,--as-needed")
string(APPEND CMAKE_MODULE_LINKER_FLAGS " -Wl,--as-needed")
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DIMKIT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DIMKIT_BUILD_BENCH "Build the benchmarks in bench/" ON)
set(DIMKIT_SANITIZERS "" CACHE STRING "Semicolon list of sanitizers, e.g. address;undefined")
option(DIMKIT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; scripts/fuzz)" OFF)
if(DIMKIT_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DIMKIT_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(DimkitHelpers)
include(DimkitDependencies)

enable_testing()
# What the sanitizer build runs (scripts/test): the suites labelled "sanitized" and the fuzz
# targets' regression inputs.
add_custom_target(dimkit_sanitized)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(gt)
add_subdirectory(matching)
add_subdirectory(eval)
add_subdirectory(pipelines)
add_subdirectory(apps)
if(DIMKIT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(DIMKIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

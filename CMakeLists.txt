cmake_minimum_required(VERSION 3.22)
project(volflow VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VF_WERROR "Treat warnings as errors" OFF)
option(VF_SANITIZE "Build with ASan+UBSan" OFF)
option(VF_TSAN "Build with ThreadSanitizer" OFF)
option(VF_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; adds ASan+UBSan)" OFF)
option(VF_BUILD_TESTS "Build the tests" ON)
option(VF_BUILD_BENCH "Build the benchmarks" ON)
# One ctest entry per test executable instead of one per test: a sanitizer build pays the
# process start-up (shadow memory, shared libraries) once per file rather than once per test.
option(VF_TEST_PER_EXECUTABLE "Register each test executable as a single ctest test" OFF)

include(cmake/Dependencies.cmake)
include(cmake/Warnings.cmake)
include(cmake/Python.cmake)

add_subdirectory(engine)
add_subdirectory(datasets)
add_subdirectory(passes)
add_subdirectory(distributed)
# The bench harness is part of the application (`volflow bench`), built with or without the
# micro-benchmarks below.
add_subdirectory(bench/harness)
add_subdirectory(apps)
if(VF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(VF_PYTHON_MODULE)
  add_subdirectory(python)
endif()

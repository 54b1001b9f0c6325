cmake_minimum_required(VERSION 3.25)
project(arthro VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ARTHRO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ARTHRO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ARTHRO_BUILD_BENCH "Build the benchmarks in bench/ (with the tests)" ON)
option(ARTHRO_TSAN_TESTS "Build tests/tsan_tests: sim/ under ThreadSanitizer (.ci/run runs it)" OFF)
option(ARTHRO_BROWSER_TEST "Build the report's browser test (npm installs playwright-core beside plotly.js; needs Node.js >= 20)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
if(ARTHRO_SANITIZE)
  # -O1 -g1 (after the build type's flags, so they win): half the compile time of -O2 -g on the
  # CGAL units (repair.cpp: 337 s instead of 673 s), and line tables are all a report needs.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every folder includes from the repository root: #include "mesh/decimate.h".
set(ARTHRO_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(common)
add_subdirectory(mesh)
add_subdirectory(sim)
add_subdirectory(imaging)
add_subdirectory(export)
add_subdirectory(optimize)
add_subdirectory(pipeline)

if(ARTHRO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # Benchmarks (Google Benchmark) share the tests' support; built, never run by ctest.
  if(ARTHRO_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
endif()

# Developer tools (sample generation); not installed.
add_executable(make_ground_truth tools/make_ground_truth.cpp)
target_link_libraries(make_ground_truth PRIVATE arthro_mesh)

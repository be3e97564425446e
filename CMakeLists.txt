cmake_minimum_required(VERSION 3.18)
project(mimukit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MIMU_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MIMU_BUILD_BENCH "Build the Google Benchmark programs" ON)
# libFuzzer targets in fuzz/ (clang only; use a separate build dir, scripts/ci_fuzz.sh).
option(MIMU_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(cmake/Dependencies.cmake)
include(cmake/Package.cmake)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(MIMU_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MIMU_BUILD_FUZZERS needs clang: configure with CC=clang CXX=clang++")
  endif()
  # Every library is instrumented for coverage and checked by ASan/UBSan; only the fuzz
  # targets link libFuzzer's main (-fsanitize=fuzzer, fuzz/CMakeLists.txt).
  # -gline-tables-only (after the configuration's -g, so it wins): file:line in every
  # sanitizer stack at 30 % less compile time and 1/7 of the objects' size than full -g
  # (smoother/problem.cc, clang 14: 92 s against 131 s).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(filters)
add_subdirectory(calib)
add_subdirectory(smoother)
add_subdirectory(eval)
add_subdirectory(apps)
mimu_install_package()
if(MIMU_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python module mimukit (optional: skipped with a message without pybind11 and numpy).
add_subdirectory(python)
if(MIMU_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MIMU_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

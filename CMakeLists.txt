cmake_minimum_required(VERSION 3.20)
project(pickplace VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Calibration-and-motion toolkit for vision-guided pick and place with a small arm")

option(PICKPLACE_BUILD_TESTS "Build the unit and regression tests" ON)
option(PICKPLACE_BUILD_BENCHMARKS "Build the Google Benchmark kernels and benchmark commands" ON)
option(PICKPLACE_BUILD_APPS "Build the pickplace command-line program" ON)
option(PICKPLACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PICKPLACE_FUZZ "Instrument the project's code for libFuzzer's coverage (clang only; the fuzz targets in tests/fuzz are built with clang either way)" OFF)
option(PICKPLACE_WERROR "Treat warnings in the project's own code as errors" ON)
set(PICKPLACE_TEST_OPTIMIZATION "-O1" CACHE STRING
    "Optimisation flag for the test executables' own code (empty: the build type's)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(PickplaceDependencies)
include(PickplaceHelpers)

# Libraries in dependency order (docs/CONVENTIONS.md): core <- camera <- cell <- {calib, vision,
# motion, datasets}; motion <- driver; {datasets, motion, driver} <- sim <- tasks <- apps;
# report needs only core.
foreach(dir core camera cell motion driver calib datasets vision sim tasks report apps)
  if(dir STREQUAL "apps" AND NOT PICKPLACE_BUILD_APPS)
    continue()
  endif()
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# Support the tests and the benchmarks share; nothing above links it.
if(PICKPLACE_BUILD_TESTS OR PICKPLACE_BUILD_BENCHMARKS)
  add_subdirectory(testing)
endif()
if(PICKPLACE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PICKPLACE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

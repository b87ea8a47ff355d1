cmake_minimum_required(VERSION 3.25)
project(towerscan VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(TOWERSCAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(TOWERSCAN_SANITIZE)
  # -g1: line tables are all a sanitizer report needs; full debug info of the PCL and CGAL
  # templates costs 60 % more compile time (Denoise.cpp: 82 s against 51 s of CPU, 25 MB against 11 MB).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
option(TOWERSCAN_FUZZ "Also build the libFuzzer targets of tests/fuzz (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(TowerscanWarnings)
include(TowerscanDependencies)

enable_testing()

add_subdirectory(engine)
add_subdirectory(storage)
add_subdirectory(service)
add_subdirectory(api)
add_subdirectory(server)
add_subdirectory(tests)
# Benchmarks print figures of the Release build; under the sanitizers they would only cost CI time.
if(NOT TOWERSCAN_SANITIZE)
  add_subdirectory(bench)
endif()
if(TOWERSCAN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

cmake_minimum_required(VERSION 3.25)
project(corvid VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(CORVID_BUILD_TESTS "Build the Catch2 test suite" ON)
option(CORVID_BUILD_BENCH "Build the Google Benchmark suite (host only)" OFF)
option(CORVID_BUILD_FUZZ "Build the libFuzzer targets (clang only)" OFF)

# One warning policy for every target of ours; third-party headers come in
# as SYSTEM includes so their warnings are not ours to fix.
add_library(corvid_warnings INTERFACE)
target_compile_options(corvid_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Wunused -Woverloaded-virtual -Wdouble-promotion
  -Wformat=2 -Werror)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "arm")
  # GCC notes that the ABI for passing NEON vectors changed in GCC 7; we
  # build everything with one compiler, so the note is noise.
  target_compile_options(corvid_warnings INTERFACE -Wno-psabi)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

add_subdirectory(src/core)
add_subdirectory(drivers)
add_subdirectory(src/control)
add_subdirectory(src/sim)
add_subdirectory(src/tools)
add_subdirectory(src/dashboard)
add_subdirectory(src/daemon)
add_subdirectory(src/corvidctl)

if(CORVID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
if(CORVID_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
add_subdirectory(man)
add_subdirectory(completions)
add_subdirectory(packaging)

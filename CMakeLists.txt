cmake_minimum_required(VERSION 3.25)
project(utcell VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(UTCELL_WERROR "Treat compiler warnings as errors" OFF)
option(UTCELL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(UTCELL_BUILD_TESTS "Build the unit and integration tests" ON)
option(UTCELL_BUILD_BENCH "Build the benchmarks in tests/bench" ON)
# A fuzzing build (scripts/fuzz.sh, its own build directory): every utcell
# library gets libFuzzer's coverage instrumentation and ASan + UBSan.
option(UTCELL_FUZZ "Build the libFuzzer targets in tests/fuzz (Clang only)" OFF)

option(UTCELL_CCACHE "Compile through ccache when it is installed" ON)
if(UTCELL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(UTCELL_CCACHE_PROGRAM ccache)
  if(UTCELL_CCACHE_PROGRAM)
    # The sloppiness lets ccache cache translation units built with the tests'
    # precompiled header; the base directory makes the cache work across clones
    # (paths under the source tree are hashed relative to it).
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
        CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
        CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1
        ${UTCELL_CCACHE_PROGRAM})
  endif()
endif()

include(cmake/Dependencies.cmake)
include(cmake/Utcell.cmake)

add_subdirectory(engine)
add_subdirectory(hw)
add_subdirectory(storage)
add_subdirectory(api)
add_subdirectory(server)

if(UTCELL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(UTCELL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UTCELL_FUZZ needs Clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does)")
  endif()
  add_subdirectory(tests/fuzz)
endif()

# For a fuzzing build without a root CMakeLists change: pass
#   -DCMAKE_PROJECT_INCLUDE=<repo>/tests/fuzz/project_include.cmake -DUTCELL_FUZZ=ON
# CMake includes this file at the end of the root project() call, before the
# libraries exist; deferred execution cannot add a subdirectory, so the fuzz
# CMakeLists is include()d at the end of the root CMakeLists instead (it
# modifies utcell_options and links the libraries, which exist by then).
option(UTCELL_FUZZ "Build the libFuzzer targets in tests/fuzz (Clang only)" OFF)
if(UTCELL_FUZZ)
  cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL include
                 ${CMAKE_SOURCE_DIR}/tests/fuzz/CMakeLists.txt)
endif()

# Common compile options, and the helpers that turn a folder into a library or a test.

add_library(utcell_options INTERFACE)
# -Wmissing-field-initializers is off: C++20 designated initializers leave members
# at their defaults on purpose (RouteDoc{.summary = ...}).
target_compile_options(utcell_options INTERFACE -Wall -Wextra -Wpedantic
                       -Wno-missing-field-initializers
                       $<$<BOOL:${UTCELL_WERROR}>:-Werror>)
# GCC 12 reports -Wmaybe-uninitialized and -Wrestrict false positives inside Eigen and
# libstdc++ at -O2 (GCC bugs 105562, 105329); they are kept as warnings, not errors.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(utcell_options INTERFACE -Wno-error=maybe-uninitialized
                         -Wno-error=restrict)
endif()
target_include_directories(utcell_options INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(utcell_options INTERFACE BOOST_ASIO_NO_DEPRECATED
                           BOOST_BEAST_USE_STD_STRING_VIEW)
# -O1, as AddressSanitizer's documentation advises: the instrumented tests run two to
# three times faster than at -O0, and the reports keep their line numbers (-g, frame
# pointers). Assertions stay on (a Debug build defines no NDEBUG).
if(UTCELL_SANITIZE)
  target_compile_options(utcell_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=all -O1)
  target_link_options(utcell_options INTERFACE -fsanitize=address,undefined)
endif()

# utcell_module(<target> DIR <folder> [DEPS <targets>...])
# A static library of every *.cc in the folder (an interface library while it has none).
function(utcell_module target)
  cmake_parse_arguments(M "" "DIR" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${M_DIR}/*.cc)
  if(sources)
    add_library(${target} STATIC ${sources})
    target_link_libraries(${target} PUBLIC utcell_options ${M_DEPS})
  else()
    add_library(${target} INTERFACE)
    target_link_libraries(${target} INTERFACE utcell_options ${M_DEPS})
  endif()
endfunction()

# utcell_tests(<name> DIR <folder under tests/> LIBS <targets>... [LABEL <label>])
# One GoogleTest executable per folder, test_<name>, built from every *_test.cc in it
# (one test file per source file). One link per folder instead of one per file keeps a
# clean two-preset build inside the CI budget; the heavy headers every test includes
# (GoogleTest, Eigen, nlohmann-json) are precompiled once per executable. ctest still
# lists each test case on its own (gtest_discover_tests).
function(utcell_tests name)
  cmake_parse_arguments(T "" "DIR;LABEL" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${T_DIR}/*_test.cc)
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  if(NOT sources)
    return()
  endif()
  set(target test_${name})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock
                        GTest::gtest_main Threads::Threads Eigen3::Eigen
                        nlohmann_json::nlohmann_json)
  target_precompile_headers(${target} PRIVATE <gtest/gtest.h> <gmock/gmock.h>
                            <Eigen/Geometry> <nlohmann/json.hpp>)
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES LABELS ${T_LABEL} TIMEOUT 900)
  set(UTCELL_TEST_TARGETS_${name} ${target} PARENT_SCOPE)
endfunction()

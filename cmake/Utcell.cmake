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
if(UTCELL_SANITIZE)
  target_compile_options(utcell_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=all)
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
# One GoogleTest executable per *_test.cc in the folder, test_<name>_<file>, so that a
# test that does not build holds back only itself.
function(utcell_tests name)
  cmake_parse_arguments(T "" "DIR;LABEL" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${T_DIR}/*_test.cc)
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  set(targets)
  foreach(source ${sources})
    get_filename_component(stem ${source} NAME_WE)
    string(REGEX REPLACE "_test$" "" stem ${stem})
    set(target test_${name}_${stem})
    add_executable(${target} ${source})
    target_link_libraries(${target} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock
                          GTest::gtest_main Threads::Threads)
    gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                         PROPERTIES LABELS ${T_LABEL} TIMEOUT 900)
    list(APPEND targets ${target})
  endforeach()
  set(UTCELL_TEST_TARGETS_${name} ${targets} PARENT_SCOPE)
endfunction()

# libFuzzer targets (issue 11): JSON job/part request decoding and validation,
# the STL reader, the CAM CSV reader, the HTTP request path up to the
# handlers, and the VAL3 subset reader (issue 28). The root adds this directory only with UTCELL_FUZZ=ON and Clang;
# such a build is a fuzzing build: every library the targets link is compiled
# with libFuzzer's coverage instrumentation and ASan + UBSan (scripts/fuzz.sh).

# utcell_options is the interface every utcell library links, so this reaches
# the engine, api, storage and server code the targets exercise. UBSan does not
# recover: undefined behaviour is a finding, like a crash.
target_compile_options(utcell_options INTERFACE
  -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -g)
target_link_options(utcell_options INTERFACE -fsanitize=address,undefined)

set(UTCELL_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(UTCELL_FUZZ_TARGETS "")
function(utcell_fuzz_target name)
  add_executable(fuzz_${name} ${UTCELL_FUZZ_DIR}/fuzz_${name}.cc)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(UTCELL_FUZZ_TARGETS ${UTCELL_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()

utcell_fuzz_target(job_request utcell_server)
utcell_fuzz_target(stl utcell_api utcell_engine_parts)
utcell_fuzz_target(cam_csv utcell_engine_planning)
utcell_fuzz_target(http utcell_server)
utcell_fuzz_target(val3_reader utcell_engine_programs)

add_custom_target(fuzz_targets DEPENDS ${UTCELL_FUZZ_TARGETS})

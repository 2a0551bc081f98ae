# Unit tests mirror the source folders; each *_test.cc tests the source file of its name
# and each folder builds into one executable (see utcell_tests in cmake/Utcell.cmake).
foreach(module core geometry ultrasound parts planning kinematics welds cell imaging programs)
  utcell_tests(engine_${module} DIR engine/${module} LIBS utcell_engine_${module})
endforeach()
utcell_tests(hw DIR hw LIBS utcell_hw)
utcell_tests(storage DIR storage LIBS utcell_storage)
utcell_tests(api DIR api LIBS utcell_api)
utcell_tests(jobs DIR server/jobs LIBS utcell_jobs)
utcell_tests(server DIR server LIBS utcell_server)
utcell_tests(integration DIR integration LIBS utcell_server LABEL integration)
foreach(target ${UTCELL_TEST_TARGETS_integration})
  add_dependencies(${target} utcell-server)
  target_compile_definitions(${target} PRIVATE
    UTCELL_SERVER_BINARY="$<TARGET_FILE:utcell-server>")
endforeach()

if(UTCELL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The README's walkthrough, its ```sh blocks run verbatim against the real server
# (bash, curl and jq; see the script).
add_test(NAME walkthrough
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/walkthrough_test.sh
                 --server $<TARGET_FILE:utcell-server>
                 --readme ${PROJECT_SOURCE_DIR}/README.md --timeout 240)
set_tests_properties(walkthrough PROPERTIES LABELS integration TIMEOUT 300)

# The web viewer in a real browser: headless Chromium through chromedriver, with
# Debian's python3-selenium (so the system's python3, whatever python3 is first on
# PATH), against the real server on loopback; screenshots under the build folder.
# scripts/install-deps.sh --test installs chromium, chromium-driver and
# python3-selenium.
find_program(UTCELL_CHROMEDRIVER chromedriver PATHS /usr/bin)
find_program(UTCELL_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
# The NDE export's integration test reads the file back with the system's python3
# and its python3-h5py and python3-jsonschema (tests/nde/check_nde.py), and scans
# examples/panel.stl.
set_source_files_properties(integration/nde_export_test.cc PROPERTIES COMPILE_DEFINITIONS
  "UTCELL_NDE_CHECKER=\"${CMAKE_CURRENT_SOURCE_DIR}/nde/check_nde.py\";UTCELL_SYSTEM_PYTHON=\"${UTCELL_SYSTEM_PYTHON}\";UTCELL_PANEL_STL=\"${PROJECT_SOURCE_DIR}/examples/panel.stl\"")
add_test(NAME viewer_browser
         COMMAND ${UTCELL_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer_test.py
                 --server $<TARGET_FILE:utcell-server>
                 --chromedriver ${UTCELL_CHROMEDRIVER}
                 --out ${CMAKE_BINARY_DIR}/screenshots --timeout 110)
set_tests_properties(viewer_browser PROPERTIES LABELS "integration;browser" TIMEOUT 120)

# docs/api.md is the served OpenAPI document rendered (scripts/gen-api-doc.py):
# it fails when the two have drifted apart (regenerate it, as its header says).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME api_doc_is_current
           COMMAND bash -c "set -euo pipefail; out=$(mktemp); trap 'rm -f $out' EXIT; \
\"$1\" \"$2\" --server \"$3\" -o \"$out\"; diff -u \"$4\" \"$out\""
                   check ${Python3_EXECUTABLE}
                   ${PROJECT_SOURCE_DIR}/scripts/gen-api-doc.py
                   $<TARGET_FILE:utcell-server> ${PROJECT_SOURCE_DIR}/docs/api.md)
  set_tests_properties(api_doc_is_current PROPERTIES LABELS integration TIMEOUT 120)
endif()

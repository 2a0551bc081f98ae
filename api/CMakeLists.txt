# api/: HTTP-agnostic handlers. It links the engine modules its endpoints call.
utcell_module(utcell_api DIR api
              DEPS utcell_storage nlohmann_json::nlohmann_json prometheus-cpp::core
                   utcell_engine_geometry utcell_engine_planning utcell_engine_ultrasound
                   utcell_engine_imaging utcell_engine_parts utcell_engine_cell
                   utcell_engine_kinematics utcell_engine_welds
                   utcell_engine_programs utcell_hw utcell_libzip utcell_hdf5)

# The web viewer's files (web/) and the three.js bundle it uses (Debian's
# libjs-three: three.min.js with the GLTFLoader and OrbitControls of its
# examples), embedded into a generated source at build time.
set(UTCELL_THREE_DIR /usr/share/javascript/three CACHE PATH
    "Where Debian's libjs-three installs three.js")
set(three_files ${UTCELL_THREE_DIR}/three.min.js
    ${UTCELL_THREE_DIR}/examples/js/loaders/GLTFLoader.js
    ${UTCELL_THREE_DIR}/examples/js/controls/OrbitControls.js)
foreach(f IN LISTS three_files)
  if(NOT EXISTS ${f})
    message(FATAL_ERROR "${f} not found: install libjs-three "
                        "(scripts/install-deps.sh) or set UTCELL_THREE_DIR")
  endif()
endforeach()
set(web_dir ${PROJECT_SOURCE_DIR}/web)
set(web_manifest ${CMAKE_CURRENT_BINARY_DIR}/web_assets.manifest)
string(REPLACE ";" "," three_list "${three_files}")
file(WRITE ${web_manifest}.in
     "/|text/html|${web_dir}/index.html\n"
     "/app.css|text/css|${web_dir}/app.css\n"
     "/app.js|text/javascript|${web_dir}/app.js\n"
     "/favicon.svg|image/svg+xml|${web_dir}/favicon.svg\n"
     "/vendor/three.js|text/javascript|${three_list}\n")
file(COPY_FILE ${web_manifest}.in ${web_manifest} ONLY_IF_DIFFERENT)
set(web_assets_cc ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc)
add_custom_command(
  OUTPUT ${web_assets_cc}
  COMMAND ${CMAKE_COMMAND} -DMANIFEST=${web_manifest} -DOUTPUT=${web_assets_cc}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
  DEPENDS ${web_manifest} ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
          ${web_dir}/index.html ${web_dir}/app.css ${web_dir}/app.js
          ${web_dir}/favicon.svg ${three_files}
  COMMENT "Embedding the web viewer's files"
  VERBATIM)
target_sources(utcell_api PRIVATE ${web_assets_cc})

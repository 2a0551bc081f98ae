# Google Benchmark executables, one per bench_*.cc; they are built, not run, by ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cc)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE utcell_server utcell_engine benchmark::benchmark)
endforeach()

# The storage path alone against write+fdatasync (tests/bench/scan_tube.sh runs it).
add_executable(scan_store_replay scan_store_replay.cc)
target_link_libraries(scan_store_replay PRIVATE utcell_storage)

# The daemon: everything but main() is a library so that tests link it; the
# jobs it runs are a library of their own (jobs/).
add_subdirectory(jobs)
file(GLOB server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM server_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(utcell_server STATIC ${server_sources})
target_link_libraries(utcell_server PUBLIC utcell_options utcell_jobs utcell_api utcell_hw utcell_storage
                      Boost::headers Threads::Threads)
add_executable(utcell-server main.cc)
target_link_libraries(utcell-server PRIVATE utcell_server)

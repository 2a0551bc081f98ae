# Every dependency is a Debian package; scripts/install-deps.sh installs them.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.81 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(prometheus-cpp REQUIRED CONFIG COMPONENTS core)
find_package(zstd REQUIRED CONFIG)
# libzip (libzip-dev: the VAL3 export's zip). Its CMake package names the zipcmp
# tools, which Debian ships apart (libzip-tools), so it is found by pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip>=1.7)
add_library(utcell_libzip INTERFACE)
target_link_libraries(utcell_libzip INTERFACE PkgConfig::LIBZIP)
# xxHash (libxxhash-dev: the content hash of the ETags) ships no CMake package.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
add_library(utcell_xxhash INTERFACE)
target_include_directories(utcell_xxhash SYSTEM INTERFACE ${XXHASH_INCLUDE_DIR})
target_link_libraries(utcell_xxhash INTERFACE ${XXHASH_LIBRARY})

# Debian ships OpenCV's CMake package only with the meta package libopencv-dev; the
# build uses just core and imgproc, so it finds those modules directly. PNGs are
# written with libpng (engine/imaging/png.h): OpenCV's imgcodecs would bring GDAL and
# its kin into the runtime image.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc)
  find_library(OpenCV_${module}_LIBRARY opencv_${module} REQUIRED)
endforeach()
add_library(utcell_opencv INTERFACE)
target_include_directories(utcell_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIR})
target_link_libraries(utcell_opencv INTERFACE ${OpenCV_imgproc_LIBRARY}
                      ${OpenCV_core_LIBRARY})
find_package(PNG 1.6 REQUIRED)  # libpng-dev
# HDF5's C library (libhdf5-dev, Debian's serial build under
# /usr/include/hdf5/serial) for the NDE file export (api/nde_export.h), found by
# pkg-config: FindHDF5 compiles a C test program, and the project enables C++
# alone. The export deflates the A-scans' chunks itself, on worker threads, with
# the zlib HDF5 links too (zlib1g-dev).
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5>=1.10.3)
find_package(ZLIB REQUIRED)
add_library(utcell_hdf5 INTERFACE)
target_link_libraries(utcell_hdf5 INTERFACE PkgConfig::HDF5 ZLIB::ZLIB)

if(UTCELL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(UTCELL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

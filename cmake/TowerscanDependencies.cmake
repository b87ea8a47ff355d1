# Every dependency comes from Debian 12 packages (deploy/install-deps.sh).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
find_package(nanoflann REQUIRED)
# PCL's config looks for VTK (only its visualisation needs it) and Debian's VTK
# config then fails on missing MPI targets, so tell CMake VTK is not wanted.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
# The engine reads PCD through PCL; bench/pcl_baseline_bench runs the plain PCL pipeline.
find_package(PCL 1.12 REQUIRED COMPONENTS common io search kdtree filters sample_consensus segmentation surface)
find_package(CGAL REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
# libpq (libpq-dev): CMake's FindPostgreSQL also wants the server headers, so by hand.
find_path(LIBPQ_INCLUDE_DIR libpq-fe.h PATH_SUFFIXES postgresql REQUIRED)
find_library(LIBPQ_LIBRARY pq REQUIRED)
add_library(towerscan_libpq INTERFACE)
target_include_directories(towerscan_libpq SYSTEM INTERFACE ${LIBPQ_INCLUDE_DIR})
target_link_libraries(towerscan_libpq INTERFACE ${LIBPQ_LIBRARY})
find_package(OpenSSL REQUIRED COMPONENTS SSL Crypto)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
# The signed PDF reports (api/pdf/): cairo's PDF surface and librsvg for the SVG pictures.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOWERSCAN_PDF REQUIRED IMPORTED_TARGET cairo-pdf librsvg-2.0)

# Debian's libopencv-core-dev and libopencv-imgproc-dev ship no CMake config
# (that comes with the much larger libopencv-dev), so locate the two modules by hand.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_CORE_LIBRARY opencv_core REQUIRED)
find_library(OPENCV_IMGPROC_LIBRARY opencv_imgproc REQUIRED)
add_library(towerscan_opencv INTERFACE)
target_include_directories(towerscan_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
target_link_libraries(towerscan_opencv INTERFACE ${OPENCV_IMGPROC_LIBRARY} ${OPENCV_CORE_LIBRARY})

add_library(towerscan_pcl INTERFACE)
target_include_directories(towerscan_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(towerscan_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(towerscan_pcl INTERFACE ${PCL_DEFINITIONS})

# Debian's cpp-httplib is the split build: declarations in httplib.h, code in
# libcpp-httplib.so, compiled with OpenSSL, zlib and brotli. The same three
# defines must be set here or the classes' layouts differ from the library's.
find_path(HTTPLIB_INCLUDE_DIR httplib.h REQUIRED)
find_library(HTTPLIB_LIBRARY cpp-httplib REQUIRED)
add_library(towerscan_httplib INTERFACE)
target_include_directories(towerscan_httplib SYSTEM INTERFACE ${HTTPLIB_INCLUDE_DIR})
target_compile_definitions(towerscan_httplib INTERFACE
  CPPHTTPLIB_OPENSSL_SUPPORT CPPHTTPLIB_ZLIB_SUPPORT CPPHTTPLIB_BROTLI_SUPPORT)
target_link_libraries(towerscan_httplib INTERFACE ${HTTPLIB_LIBRARY} OpenSSL::SSL OpenSSL::Crypto Threads::Threads)

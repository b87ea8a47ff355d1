# The geometry library: no HTTP, SQL or JSON. One stage per folder; PCL, OpenCV
# and CGAL stay inside .cpp files, so only Eigen is public.
file(GLOB_RECURSE ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(towerscan_engine STATIC ${ENGINE_SOURCES})
target_include_directories(towerscan_engine PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_engine
  PUBLIC Eigen3::Eigen
  PRIVATE OpenMP::OpenMP_CXX nanoflann::nanoflann towerscan_pcl towerscan_opencv CGAL::CGAL Threads::Threads)
towerscan_warnings(towerscan_engine)

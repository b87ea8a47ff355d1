# Benchmark programs: they print figures for docs/PERFORMANCE.md and docs/ACCURACY.md; never tests.
add_library(towerscan_bench_support STATIC support/ServeProcess.cpp support/DenseFaces.cpp)
target_include_directories(towerscan_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_bench_support PUBLIC towerscan_server)
towerscan_warnings(towerscan_bench_support)

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE towerscan_bench_support towerscan_pcl OpenMP::OpenMP_CXX)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  towerscan_warnings(${name})
endforeach()

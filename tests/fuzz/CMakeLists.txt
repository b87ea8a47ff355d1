# libFuzzer targets (TOWERSCAN_FUZZ=ON, clang only): `make fuzz` runs them. The gcc build
# replays the corpora through the same entry points instead (fuzz_replay_tests in ctest).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TOWERSCAN_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(TOWERSCAN_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)

# Only the code under test, instrumented: the readers and the request-body parsers, not the
# whole engine (PCL, CGAL and OpenCV stages would triple the build for nothing fuzzed).
# parseStationTransform checks rigidity with engine/registration, which brings its ICP along.
file(GLOB fuzzed_sources CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/engine/io/*.cpp ${PROJECT_SOURCE_DIR}/engine/core/*.cpp
     ${PROJECT_SOURCE_DIR}/engine/registration/*.cpp ${PROJECT_SOURCE_DIR}/engine/spatial/*.cpp
     ${PROJECT_SOURCE_DIR}/engine/preprocess/VoxelDownsample.cpp
     ${PROJECT_SOURCE_DIR}/engine/preprocess/RadixSort.cpp)
add_library(towerscan_fuzzed STATIC ${fuzzed_sources}
            ${PROJECT_SOURCE_DIR}/api/RequestBodies.cpp ${PROJECT_SOURCE_DIR}/api/Text.cpp
            ${PROJECT_SOURCE_DIR}/api/Problem.cpp ${PROJECT_SOURCE_DIR}/api/Stations.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/FuzzTargets.cpp)
target_include_directories(towerscan_fuzzed PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_fuzzed PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                                       PRIVATE towerscan_pcl OpenMP::OpenMP_CXX nanoflann::nanoflann)
target_compile_options(towerscan_fuzzed PRIVATE ${TOWERSCAN_FUZZ_FLAGS})
towerscan_warnings(towerscan_fuzzed)

set(fuzz_entries ply=fuzzPly pcd=fuzzPcd text=fuzzText ptx=fuzzPtx las=fuzzLas e57=fuzzE57
                 check_body=fuzzCheckBody station_transform=fuzzStationTransform)
set(fuzz_targets)
foreach(entry IN LISTS fuzz_entries)
  string(REPLACE "=" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 function)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/FuzzMain.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE TOWERSCAN_FUZZ_ENTRY=${function})
  target_compile_options(fuzz_${name} PRIVATE ${TOWERSCAN_FUZZ_FLAGS})
  target_link_libraries(fuzz_${name} PRIVATE towerscan_fuzzed)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  towerscan_warnings(fuzz_${name})
  list(APPEND fuzz_targets fuzz_${name})
endforeach()
add_custom_target(fuzz_all DEPENDS ${fuzz_targets})

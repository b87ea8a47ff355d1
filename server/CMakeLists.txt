# main, configuration, the CLI, the job queue and the worker pool: the only owner of threads.
file(GLOB_RECURSE SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER SERVER_SOURCES EXCLUDE REGEX "/main\\.cpp$")
add_library(towerscan_server STATIC ${SERVER_SOURCES})
target_include_directories(towerscan_server PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_server
  PUBLIC towerscan_api towerscan_service towerscan_storage towerscan_engine CLI11::CLI11
         towerscan_httplib
  PRIVATE spdlog::spdlog Threads::Threads)
towerscan_warnings(towerscan_server)

add_executable(towerscan main.cpp)
target_include_directories(towerscan PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan PRIVATE towerscan_server)
target_compile_definitions(towerscan PRIVATE TOWERSCAN_VERSION="${PROJECT_VERSION}")
set_target_properties(towerscan PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
towerscan_warnings(towerscan)

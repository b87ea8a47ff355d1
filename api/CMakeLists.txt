# HTTP handlers and the JSON wire format: the only place nlohmann's to_json lives.
file(GLOB_RECURSE API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(towerscan_api STATIC ${API_SOURCES})
target_include_directories(towerscan_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_api PUBLIC towerscan_storage nlohmann_json::nlohmann_json
                                    towerscan_httplib
                                    PRIVATE spdlog::spdlog)
towerscan_warnings(towerscan_api)

# The jobs and checks between the engine and storage below and api and server above: the
# analysis job, the assembly checks, the stored analyses, and the report document they store.
file(GLOB_RECURSE SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(towerscan_service STATIC ${SERVICE_SOURCES})
target_include_directories(towerscan_service PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_service PUBLIC towerscan_engine towerscan_storage
                                        nlohmann_json::nlohmann_json
                      PRIVATE OpenSSL::Crypto)
towerscan_warnings(towerscan_service)

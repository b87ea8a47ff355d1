# HTTP handlers and the JSON wire format: the only place nlohmann's to_json lives.
file(GLOB_RECURSE API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(towerscan_api STATIC ${API_SOURCES})
target_include_directories(towerscan_api PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_api PUBLIC towerscan_service towerscan_storage towerscan_engine
                                    nlohmann_json::nlohmann_json towerscan_httplib)
# GET /api/v1/version answers the project version, as `towerscan --version` does.
target_compile_definitions(towerscan_api PRIVATE TOWERSCAN_VERSION="${PROJECT_VERSION}")
# cairo and librsvg for the PDF reports; only api/pdf/*.cpp include them.
target_link_libraries(towerscan_api PRIVATE PkgConfig::TOWERSCAN_PDF)
towerscan_warnings(towerscan_api)

# The dashboard (api/web/) compiled into the binary, so it serves from any working directory.
set(TOWERSCAN_WEB_FILES index.html app.js erection.js style.css favicon.svg)
list(TRANSFORM TOWERSCAN_WEB_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/ OUTPUT_VARIABLE web_paths)
string(REPLACE ";" "," web_names "${TOWERSCAN_WEB_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/WebAssets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/WebAssets.cpp
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DFILES=${web_names}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${web_paths} ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding api/web/ (the dashboard)"
  VERBATIM)
target_sources(towerscan_api PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/WebAssets.cpp)

# SQLite (WAL) or PostgreSQL (libpq), numbered migrations, prepared statements; scan files on disk.
file(GLOB_RECURSE STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(towerscan_storage STATIC ${STORAGE_SOURCES})
# Rows of strings, numbers and arrays: storage uses nothing of the engine.
target_include_directories(towerscan_storage PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(towerscan_storage PRIVATE SQLite::SQLite3 towerscan_libpq OpenSSL::Crypto)
towerscan_warnings(towerscan_storage)

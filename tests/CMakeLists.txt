# Tests mirror the source tree: one executable per layer, discovered by ctest.
include(GoogleTest)

set(TOWERSCAN_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/tests/data/real" CACHE PATH
    "Folder of real public scans (tests/data/real, copied from shared/data/real with its SOURCES.md)")

function(towerscan_test_suite name folder)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/support/TestSupport.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    TOWERSCAN_REAL_DATA_DIR="${TOWERSCAN_REAL_DATA_DIR}"
    TOWERSCAN_BINARY="$<TARGET_FILE:towerscan>"
    TOWERSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} towerscan)
  towerscan_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                       ${TOWERSCAN_SUITE_PROPERTIES_${name}})
endfunction()

# One real PostgreSQL for the whole ctest run (tests/support/postgres.sh), shared by the
# suites that test both backends; each test makes a database of its own on it.
set(TOWERSCAN_TEST_POSTGRES_FILE ${CMAKE_BINARY_DIR}/postgres-test.url)
add_test(NAME postgres_start COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres.sh start
                                     ${TOWERSCAN_TEST_POSTGRES_FILE})
add_test(NAME postgres_stop COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres.sh stop
                                    ${TOWERSCAN_TEST_POSTGRES_FILE})
set_tests_properties(postgres_start PROPERTIES FIXTURES_SETUP postgres)
set_tests_properties(postgres_stop PROPERTIES FIXTURES_CLEANUP postgres)
set(TOWERSCAN_POSTGRES_TEST_PROPERTIES
    FIXTURES_REQUIRED postgres ENVIRONMENT TOWERSCAN_TEST_POSTGRES=${TOWERSCAN_TEST_POSTGRES_FILE})
set(TOWERSCAN_SUITE_PROPERTIES_storage_tests ${TOWERSCAN_POSTGRES_TEST_PROPERTIES})

towerscan_test_suite(engine_tests engine towerscan_engine)
# Counting operator new/delete for the memory tests (tests/engine/pipeline/AnalyzeMemoryTest).
target_sources(engine_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/HeapCounter.cpp)
towerscan_test_suite(storage_tests storage towerscan_storage)
target_sources(storage_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/PostgresSupport.cpp)
towerscan_test_suite(service_tests service towerscan_service)
towerscan_test_suite(api_tests api towerscan_api)
towerscan_test_suite(server_tests server towerscan_server)
# Every response the e2e tests receive is logged (tests/e2e/ServerProcess.cpp) and then
# validated against openapi.yaml: the log is cleared first, the e2e tests fill it, and
# openapi_responses reads it after all of them. The e2e tests take the shared PostgreSQL too;
# the clear is a setup of that fixture as well, because a gtest suite's properties can name
# only one fixture it requires.
set(TOWERSCAN_RESPONSE_LOG_DIR ${CMAKE_BINARY_DIR}/e2e-responses)
set(TOWERSCAN_SUITE_PROPERTIES_e2e_tests ${TOWERSCAN_POSTGRES_TEST_PROPERTIES}
    FIXTURES_SETUP e2e_responses)
towerscan_test_suite(e2e_tests e2e towerscan_engine towerscan_storage towerscan_httplib
                     nlohmann_json::nlohmann_json)
target_sources(e2e_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/PostgresSupport.cpp)
target_compile_definitions(e2e_tests PRIVATE TOWERSCAN_RESPONSE_LOG_DIR="${TOWERSCAN_RESPONSE_LOG_DIR}")
add_test(NAME openapi_responses_clear
         COMMAND ${CMAKE_COMMAND} -E rm -rf ${TOWERSCAN_RESPONSE_LOG_DIR})
set_tests_properties(openapi_responses_clear PROPERTIES FIXTURES_SETUP "postgres")
# openapi.yaml linted by @redocly/cli at zero warnings, and every logged response validated
# against it (tests/openapi/run.sh; the npm packages from the committed lock).
add_test(NAME openapi_lint
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/openapi/run.sh lint ${CMAKE_BINARY_DIR}/openapi-node)
add_test(NAME openapi_responses
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/openapi/run.sh responses
                 ${CMAKE_BINARY_DIR}/openapi-node ${TOWERSCAN_RESPONSE_LOG_DIR})
set_tests_properties(openapi_lint openapi_responses PROPERTIES TIMEOUT 300 RESOURCE_LOCK openapi_node)
set_tests_properties(openapi_responses PROPERTIES FIXTURES_REQUIRED e2e_responses)
add_test(NAME deploy_files COMMAND bash ${PROJECT_SOURCE_DIR}/tests/deploy/check_deploy.sh $<TARGET_FILE:towerscan>)
if(TOWERSCAN_SANITIZE)
  set_tests_properties(deploy_files PROPERTIES ENVIRONMENT TOWERSCAN_SANITIZED_BUILD=1)
endif()

# The fuzz targets' seeds and findings, replayed by the ordinary build (tests/fuzz).
add_executable(fuzz_replay_tests fuzz/FuzzReplayTest.cpp fuzz/FuzzTargets.cpp support/TestSupport.cpp)
target_include_directories(fuzz_replay_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_replay_tests PRIVATE towerscan_api GTest::gtest GTest::gtest_main)
target_compile_definitions(fuzz_replay_tests PRIVATE
  TOWERSCAN_REAL_DATA_DIR="${TOWERSCAN_REAL_DATA_DIR}"
  TOWERSCAN_BINARY="$<TARGET_FILE:towerscan>"
  TOWERSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
towerscan_warnings(fuzz_replay_tests)
gtest_discover_tests(fuzz_replay_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# The dashboard in Debian's headless Chromium (playwright-core installed by npm ci into the build dir).
add_test(NAME dashboard_browser
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/dashboard/run.sh $<TARGET_FILE:towerscan>
                 ${CMAKE_BINARY_DIR}/dashboard-node)
set_tests_properties(dashboard_browser PROPERTIES TIMEOUT 180)
# Resumable uploads by tus-js-client (npm ci from the committed lock into the build dir),
# cut mid-body and resumed, and across a server restart.
add_test(NAME tus_client
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/tus/run.sh $<TARGET_FILE:towerscan>
                 ${CMAKE_BINARY_DIR}/tus-node)
set_tests_properties(tus_client PROPERTIES TIMEOUT 180)
# docs/WALKTHROUGH.md's commands against a real server (rules in the script's header).
add_test(NAME docs_walkthrough
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/docs/walkthrough_test.sh $<TARGET_FILE:towerscan>)
set_tests_properties(docs_walkthrough PROPERTIES TIMEOUT 360)
# clients/python/towerscan.py against the real server (tests/clients/python), on Debian's
# python3 with python3-requests (deploy/install-deps.sh), as the client's users run it. The
# resumable (tus) tests are their own entry: they need the /api/v1/uploads routes.
set(TOWERSCAN_PYTHON3 /usr/bin/python3 CACHE FILEPATH "Debian's python3, for the client's tests")
foreach(suite IN ITEMS "python_client;ClientTest BusyServerTest" "python_client_resumable;ResumableUploadTest")
  list(GET suite 0 name)
  list(GET suite 1 classes)
  string(REPLACE " " ";" classes "${classes}")
  list(TRANSFORM classes PREPEND "test_client.")
  add_test(NAME ${name} COMMAND ${TOWERSCAN_PYTHON3} -m unittest -v ${classes}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/clients/python)
  set_tests_properties(${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
                       "TOWERSCAN_BINARY=$<TARGET_FILE:towerscan>;PYTHONDONTWRITEBYTECODE=1")
endforeach()
# A file including a layer above its own (engine < storage < service < api < server) fails.
add_test(NAME layering
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/tests/layers/check_layers.cmake)

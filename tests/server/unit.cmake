# C++ unit tests of the server's parts that need no sockets: footprints, tokens, the store,
# sessions with per-user undo (a fake sink), client messages, frame headers, exports, the
# OpenAPI description against the route table, the frame scheduler with a fake render queue (no
# GL, no threads), and the frame service on a real render thread (its pictures, a failed commit
# injected with an SQLite trigger).
# Label server.
glint_add_gtest(server_unit_tests server
  ${CMAKE_CURRENT_LIST_DIR}/footprint_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/session_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/actor_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/ownership_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/messages_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/rest_routes_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/frame_service_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/frame_scheduler_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/recording_sink.h
  ${CMAKE_CURRENT_LIST_DIR}/test_dirs.h
  ${CMAKE_CURRENT_LIST_DIR}/manual_runner.h
  ${CMAKE_CURRENT_LIST_DIR}/painting_queue.h
  ${CMAKE_CURRENT_LIST_DIR}/ws_connection_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/render_jobs_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/webhooks_test.cpp
)
# The frame service test injects a failing commit with an SQLite trigger.
find_package(SQLite3 REQUIRED)
target_link_libraries(server_unit_tests PRIVATE glint_server glint_renderer glint_protocol
                      glint_core nlohmann_json::nlohmann_json SQLite::SQLite3)
# The connection test runs ws_connection.h (private to the server) over Beast's test::stream.
find_package(Boost REQUIRED)
target_include_directories(server_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
target_link_libraries(server_unit_tests PRIVATE Boost::headers)
# Beast's test::stream, like Asio's scheduler in ws_server.cpp, trips GCC 12's -Wnull-dereference.
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/ws_connection_test.cpp
                            PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)

# The store suite (store.h): each TEST_P runs on SQLite (label server) and on PostgreSQL (label
# cluster: a throwaway server from the postgres fixture, tests/cluster). The SQLite-only tests
# (its WAL, its checkpoints, the migration of its first schema) run with label server.
find_package(PostgreSQL REQUIRED)
add_executable(store_tests
  ${CMAKE_CURRENT_LIST_DIR}/store_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/blob_store_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_stores.h
  ${CMAKE_CURRENT_LIST_DIR}/test_dirs.h
)
target_link_libraries(store_tests PRIVATE GTest::gtest GTest::gtest_main glint_warnings
                      glint_server glint_renderer glint_protocol glint_core
                      nlohmann_json::nlohmann_json SQLite::SQLite3 PostgreSQL::PostgreSQL)
gtest_discover_tests(store_tests TEST_FILTER "-*/Postgres" DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS server)
gtest_discover_tests(store_tests TEST_FILTER "*/Postgres" DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS cluster FIXTURES_REQUIRED postgres
                     ENVIRONMENT "GLINT_TEST_POSTGRES_FILE=${GLINT_TEST_POSTGRES_FILE}")

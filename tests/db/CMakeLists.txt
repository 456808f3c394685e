# Database tests: each runs against a real PostgreSQL server (the embedded cluster that the test
# command starts), in a database of its own that is dropped afterwards.
add_library(relay_test_database STATIC test_database.cpp test_login.cpp process.cpp)
target_include_directories(relay_test_database PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relay_test_database PUBLIC relay::db GTest::gtest)
target_compile_definitions(relay_test_database PUBLIC
  RELAY_PG_LOCAL_SCRIPT="${PROJECT_SOURCE_DIR}/deploy/pg-local"
  RELAY_SCHEMA_DIR_FOR_TESTS="${PROJECT_SOURCE_DIR}/schema")

add_executable(db_tests
  array_text_test.cpp
  migrator_test.cpp
  copy_pipeline_test.cpp
  connection_test.cpp
  binary_copy_test.cpp
  roles_test.cpp
  schema_test.cpp
  relay_db_cli_test.cpp
  command_safety_test.cpp
  operator_command_test.cpp
  session_test.cpp
  tls_policy_test.cpp
  scan_summaries_test.cpp
  sensor_clock_test.cpp
  history_storage_test.cpp
  history_questions_test.cpp
  bench_history_test.cpp
)
target_link_libraries(db_tests PRIVATE relay_test_database relay::db relay::signing
  GTest::gtest_main)
target_compile_definitions(db_tests PRIVATE RELAY_DB_BINARY="$<TARGET_FILE:relay-db>")

# The latency benchmark's frame-log reading and matching and the write benchmark's claims,
# without processes or a database.
add_executable(dbcli_frame_log_test can_frame_log_test.cpp fault_figures_test.cpp
  terminal_text_test.cpp write_bench_report_test.cpp)
target_link_libraries(dbcli_frame_log_test PRIVATE relay::dbcli GTest::gtest_main)
gtest_discover_tests(dbcli_frame_log_test TEST_PREFIX "dbcli." DISCOVERY_TIMEOUT 30)
add_dependencies(db_tests relay-db)
gtest_discover_tests(db_tests TEST_PREFIX "db." DISCOVERY_TIMEOUT 30 PROPERTIES LABELS db)

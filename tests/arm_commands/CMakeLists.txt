# The arm's commands, acks, logins and the pick cell's history (schema/016, 017), on the real
# embedded cluster: each test in a database of its own (tests/db/test_database.hpp).
add_executable(arm_commands_test
  arm_test_support.cpp
  arm_commands_test.cpp
  arm_roles_test.cpp
  arm_acks_test.cpp
  arm_signed_round_trip_test.cpp
  cell_history_test.cpp
  relay_db_arm_test.cpp
)
target_link_libraries(arm_commands_test PRIVATE relay_test_database relay::db relay::signing
  GTest::gtest_main)
target_compile_definitions(arm_commands_test PRIVATE RELAY_DB_BINARY="$<TARGET_FILE:relay-db>")
add_dependencies(arm_commands_test relay-db)
gtest_discover_tests(arm_commands_test TEST_PREFIX "arm_commands." DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS db)

# Tests of relay::lower, the robot daemon: row validation, command selection, acks and records.
add_executable(lower_tests
  checked_time_test.cpp
  fetched_row_test.cpp
  command_validator_test.cpp
  command_selector_test.cpp
  lower_daemon_test.cpp
  lower_config_test.cpp
  record_writer_test.cpp
  wheel_odometry_test.cpp
)
target_link_libraries(lower_tests PRIVATE relay::lower relay_test_database relay_test_support
                      GTest::gtest_main)
gtest_discover_tests(lower_tests TEST_PREFIX "lower." DISCOVERY_TIMEOUT 30)

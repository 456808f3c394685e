add_executable(outbox_tests outbox_test.cpp outbox_commands_test.cpp outbox_host_run_test.cpp)
target_link_libraries(outbox_tests PRIVATE relay::outbox relay::signing relay_test_database
  GTest::gtest_main)
gtest_discover_tests(outbox_tests TEST_PREFIX "outbox." DISCOVERY_TIMEOUT 30)

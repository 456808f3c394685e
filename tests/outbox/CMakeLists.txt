add_executable(outbox_tests outbox_test.cpp)
target_link_libraries(outbox_tests PRIVATE relay::outbox relay_test_database GTest::gtest_main)
gtest_discover_tests(outbox_tests TEST_PREFIX "outbox." DISCOVERY_TIMEOUT 30)

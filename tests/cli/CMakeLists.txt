# Tests of relay::cli: strict JSON, configuration keys and input files every executable reads.
add_executable(cli_tests strict_json_test.cpp)
target_link_libraries(cli_tests PRIVATE relay::cli GTest::gtest_main)
gtest_discover_tests(cli_tests TEST_PREFIX "cli." DISCOVERY_TIMEOUT 30)

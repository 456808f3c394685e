# The shared library's domain logic (compact scan format, per-scan summary): no I/O, no database.
add_executable(shared_tests
  scan_packing_test.cpp
  scan_summary_test.cpp
  expected_test.cpp
  summary_stats_test.cpp
)
target_link_libraries(shared_tests PRIVATE relay::shared GTest::gtest_main)
gtest_discover_tests(shared_tests TEST_PREFIX "shared." DISCOVERY_TIMEOUT 30)

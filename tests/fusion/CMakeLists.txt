add_executable(fusion_approach_test target_approach_policy_test.cpp)
target_link_libraries(fusion_approach_test PRIVATE relay::fusion GTest::gtest_main)
gtest_discover_tests(fusion_approach_test TEST_PREFIX "fusion." DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS fusion)

add_executable(decision_policy_test decision_policy_test.cpp)
target_link_libraries(decision_policy_test PRIVATE relay::decision GTest::gtest_main)
gtest_discover_tests(decision_policy_test TEST_PREFIX "decision_policy." DISCOVERY_TIMEOUT 30)

# The policies driving the simulated platform through the simulated world.
add_executable(decision_closed_loop_test decision_closed_loop_test.cpp)
target_link_libraries(decision_closed_loop_test PRIVATE relay::decision relay::sim_world
  GTest::gtest_main)
gtest_discover_tests(decision_closed_loop_test TEST_PREFIX "decision_closed_loop." DISCOVERY_TIMEOUT 30)

# The corridor policy with turn hysteresis, on ray-cast scenes.
add_executable(decision_hysteresis_test decision_hysteresis_test.cpp)
target_link_libraries(decision_hysteresis_test PRIVATE relay::decision relay::sim_world
  GTest::gtest_main)
gtest_discover_tests(decision_hysteresis_test TEST_PREFIX "decision_hysteresis." DISCOVERY_TIMEOUT 30)

add_executable(sim_world_test sim_world_test.cpp)
target_link_libraries(sim_world_test PRIVATE relay::sim_world GTest::gtest_main)
gtest_discover_tests(sim_world_test TEST_PREFIX "sim_world." DISCOVERY_TIMEOUT 30)

add_executable(sim_laser_test sim_laser_test.cpp)
target_link_libraries(sim_laser_test PRIVATE relay::sim_laser relay_test_support GTest::gtest_main)
target_compile_definitions(sim_laser_test PRIVATE RELAY_SIM_LASER_EXE="$<TARGET_FILE:relay-sim-laser>")
add_dependencies(sim_laser_test relay-sim-laser)
gtest_discover_tests(sim_laser_test TEST_PREFIX "sim_laser." DISCOVERY_TIMEOUT 30)

# Replay of laser_scans rows: needs the embedded PostgreSQL cluster (deploy/pg-local start).
add_executable(sim_laser_replay_test sim_laser_replay_test.cpp)
target_link_libraries(sim_laser_replay_test PRIVATE relay::sim_laser relay::db
  relay_test_database GTest::gtest_main)
target_compile_definitions(sim_laser_replay_test PRIVATE
  RELAY_SIM_LASER_EXE="$<TARGET_FILE:relay-sim-laser>")
add_dependencies(sim_laser_replay_test relay-sim-laser)
gtest_discover_tests(sim_laser_replay_test TEST_PREFIX "sim_laser_replay." DISCOVERY_TIMEOUT 30)

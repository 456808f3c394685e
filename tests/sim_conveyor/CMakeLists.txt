# Tests of relay::sim_conveyor: the scenario, the belt world, the camera, the ground-truth log.
add_executable(sim_conveyor_test
  conveyor_scenario_test.cpp
  belt_world_test.cpp
  overhead_camera_test.cpp
  ground_truth_log_test.cpp
)
# imgproc for the tests' own measurements, bgsegm for the GMM the host's perception runs.
target_link_libraries(sim_conveyor_test PRIVATE relay::sim_conveyor opencv_imgproc
  opencv_bgsegm GTest::gtest_main)
gtest_discover_tests(sim_conveyor_test TEST_PREFIX "sim_conveyor." DISCOVERY_TIMEOUT 30)

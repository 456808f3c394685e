# Tests of relay::cell: scale, work volume, base angle, belt velocity, 2R kinematics,
# interception, and the conveyor-cell paper's Tables 1-4 (what reproduces and what does not).
add_executable(cell_test
  geometry_test.cpp
  belt_velocity_test.cpp
  planar_arm_test.cpp
  interception_test.cpp
  paper_figures_test.cpp
)
target_link_libraries(cell_test PRIVATE relay::cell GTest::gtest_main)
gtest_discover_tests(cell_test TEST_PREFIX "cell.")

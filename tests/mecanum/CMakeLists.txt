# Tests of relay::mecanum: wheel speeds from a twist and back, wheel odometry's kinematics.
add_executable(mecanum_test mecanum_test.cpp)
target_link_libraries(mecanum_test PRIVATE relay::mecanum GTest::gtest_main)
gtest_discover_tests(mecanum_test TEST_PREFIX "mecanum.")

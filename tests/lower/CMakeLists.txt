# Tests of the robot-side motion stack: Mecanum kinematics, CANopen drive layer, drive simulator.
add_executable(lower_mecanum_test mecanum_test.cpp)
target_link_libraries(lower_mecanum_test PRIVATE relay::mecanum GTest::gtest_main)
gtest_discover_tests(lower_mecanum_test TEST_PREFIX "lower_mecanum.")

add_executable(lower_canopen_frames_test canopen_frames_test.cpp)
target_link_libraries(lower_canopen_frames_test PRIVATE relay::canopen GTest::gtest_main)
gtest_discover_tests(lower_canopen_frames_test TEST_PREFIX "lower_canopen_frames.")

add_executable(lower_drive_bus_test drive_bus_test.cpp)
target_link_libraries(lower_drive_bus_test PRIVATE relay::canopen relay::sim_drive relay_test_loopback
                      GTest::gtest_main)
gtest_discover_tests(lower_drive_bus_test TEST_PREFIX "lower_drive_bus.")

add_executable(lower_sim_drive_test sim_drive_test.cpp)
target_link_libraries(lower_sim_drive_test PRIVATE relay::sim_drive GTest::gtest_main)
gtest_discover_tests(lower_sim_drive_test TEST_PREFIX "lower_sim_drive.")

add_executable(lower_slcan_adapter_test slcan_adapter_test.cpp)
target_link_libraries(lower_slcan_adapter_test PRIVATE relay::sim_drive relay::canopen relay::can
                      Threads::Threads GTest::gtest_main)
gtest_discover_tests(lower_slcan_adapter_test TEST_PREFIX "lower_slcan_adapter.")

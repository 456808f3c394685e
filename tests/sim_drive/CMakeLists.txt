# Tests of relay::sim_drive: the simulated CiA 402 drive and its SLCAN adapter on a pseudo-terminal.
add_executable(sim_drive_test sim_drive_test.cpp)
target_link_libraries(sim_drive_test PRIVATE relay::sim_drive relay_test_support GTest::gtest_main)
gtest_discover_tests(sim_drive_test TEST_PREFIX "sim_drive.")

add_executable(sim_drive_slcan_adapter_test slcan_adapter_test.cpp)
target_link_libraries(sim_drive_slcan_adapter_test PRIVATE relay::sim_drive relay::canopen relay::can
                      relay_test_support Threads::Threads GTest::gtest_main)
gtest_discover_tests(sim_drive_slcan_adapter_test TEST_PREFIX "sim_drive_slcan_adapter.")

# Tests of relay::canopen: frame codecs, the master's services on a fake clock, and the CiA 402
# drive layer against simulated drives.
add_executable(canopen_frames_test canopen_frames_test.cpp)
target_link_libraries(canopen_frames_test PRIVATE relay::canopen relay_test_support
                      GTest::gtest_main)
gtest_discover_tests(canopen_frames_test TEST_PREFIX "canopen_frames.")

add_executable(canopen_services_test sdo_client_test.cpp heartbeat_consumer_test.cpp
                                     cia402_state_machine_test.cpp)
target_link_libraries(canopen_services_test PRIVATE relay::canopen relay::sim_drive
                      relay_test_support GTest::gtest_main)
gtest_discover_tests(canopen_services_test TEST_PREFIX "canopen_services.")

add_executable(canopen_drive_bus_test drive_bus_test.cpp)
target_link_libraries(canopen_drive_bus_test PRIVATE relay::canopen relay::sim_drive
                      relay_test_loopback GTest::gtest_main)
gtest_discover_tests(canopen_drive_bus_test TEST_PREFIX "canopen_drive_bus.")

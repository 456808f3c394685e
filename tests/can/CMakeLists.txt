# Unit and pseudo-terminal tests of relay::can.
add_executable(can_slcan_codec_test slcan_codec_test.cpp can_frame_test.cpp)
target_link_libraries(can_slcan_codec_test PRIVATE relay::can relay_test_support GTest::gtest_main)
gtest_discover_tests(can_slcan_codec_test TEST_PREFIX "can." DISCOVERY_TIMEOUT 30)

add_executable(can_socketcan_test socketcan_test.cpp transport_factory_test.cpp)
target_link_libraries(can_socketcan_test PRIVATE relay::can GTest::gmock GTest::gtest_main)
gtest_discover_tests(can_socketcan_test TEST_PREFIX "can." DISCOVERY_TIMEOUT 30)

# Real pseudo-terminal pair (openpty, libutil) with a scripted adapter on the master side.
add_executable(can_slcan_transport_test slcan_transport_test.cpp)
target_link_libraries(can_slcan_transport_test PRIVATE relay::can relay_test_support util GTest::gmock GTest::gtest_main)
gtest_discover_tests(can_slcan_transport_test TEST_PREFIX "can." DISCOVERY_TIMEOUT 30)

# Real kernel SocketCAN on vcan0: skips on this machine, runs inside the vm_socketcan guest.
add_executable(can_socketcan_vcan_test socketcan_vcan_test.cpp)
target_link_libraries(can_socketcan_vcan_test PRIVATE relay::can relay_test_support GTest::gmock GTest::gtest_main)
gtest_discover_tests(can_socketcan_vcan_test TEST_PREFIX "can." DISCOVERY_TIMEOUT 30
                     PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

add_executable(laser_codec_test laser_codec_test.cpp)
target_link_libraries(laser_codec_test PRIVATE relay::laser GTest::gtest_main)
gtest_discover_tests(laser_codec_test TEST_PREFIX "laser_codec." DISCOVERY_TIMEOUT 30)

# The client is tested against the simulator on 127.0.0.1 with ephemeral ports.
add_executable(laser_client_test laser_client_test.cpp)
target_link_libraries(laser_client_test PRIVATE relay::laser relay::sim_laser relay_test_support GTest::gtest_main)
gtest_discover_tests(laser_client_test TEST_PREFIX "laser_client." DISCOVERY_TIMEOUT 30)

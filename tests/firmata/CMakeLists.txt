# Tests of relay::firmata (the Firmata codec and the arm's board client) and relay::sim_firmata
# (the simulated UNO), the client against the simulated board over a real pseudo-terminal.
add_executable(firmata_codec_test codec_test.cpp stream_decoder_test.cpp)
target_link_libraries(firmata_codec_test PRIVATE relay::firmata GTest::gtest_main)
gtest_discover_tests(firmata_codec_test TEST_PREFIX "firmata." DISCOVERY_TIMEOUT 30)

add_executable(firmata_sim_test uno_board_model_test.cpp)
target_link_libraries(firmata_sim_test PRIVATE relay::sim_firmata GTest::gtest_main)
gtest_discover_tests(firmata_sim_test TEST_PREFIX "firmata." DISCOVERY_TIMEOUT 30)

add_executable(firmata_board_test firmata_board_test.cpp)
target_link_libraries(firmata_board_test PRIVATE relay::firmata relay::sim_firmata
                      relay_test_support util GTest::gtest_main)
gtest_discover_tests(firmata_board_test TEST_PREFIX "firmata." DISCOVERY_TIMEOUT 30)

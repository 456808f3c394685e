add_executable(host_tests command_writer_test.cpp host_daemon_test.cpp relay_host_cli_test.cpp
  camera_pipeline_test.cpp)
target_link_libraries(host_tests PRIVATE relay::host relay_sim_laser relay_sim_world
  relay_test_database GTest::gtest_main)
target_compile_definitions(host_tests PRIVATE RELAY_HOST_BINARY="$<TARGET_FILE:relay-host>")
add_dependencies(host_tests relay-host)
gtest_discover_tests(host_tests TEST_PREFIX "host." DISCOVERY_TIMEOUT 30)

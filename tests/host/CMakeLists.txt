add_executable(host_tests command_writer_test.cpp host_daemon_test.cpp host_config_test.cpp
  relay_host_cli_test.cpp relay_host_run_test.cpp camera_pipeline_test.cpp)
# stored_commands.hpp (commands read back as the robot reads them) is shared with the outbox tests.
target_include_directories(host_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/outbox)
target_link_libraries(host_tests PRIVATE relay_test_support relay::host relay::signing relay::cli relay_sim_laser
  relay_sim_world relay_test_database GTest::gtest_main)
target_compile_definitions(host_tests PRIVATE RELAY_HOST_BINARY="$<TARGET_FILE:relay-host>")
add_dependencies(host_tests relay-host)
gtest_discover_tests(host_tests TEST_PREFIX "host." DISCOVERY_TIMEOUT 30)

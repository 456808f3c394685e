# Command signatures (canonical bytes, sign/verify, rotation) of robot and arm commands, key
# files and the relay-keys tool.
add_executable(signing_test
  canonical_command_test.cpp
  command_signature_test.cpp
  arm_command_signature_test.cpp
  key_files_test.cpp
  relay_keys_cli_test.cpp
)
target_link_libraries(signing_test PRIVATE relay::signing GTest::gmock GTest::gtest_main)
target_compile_definitions(signing_test PRIVATE RELAY_KEYS_BINARY="$<TARGET_FILE:relay-keys>")
add_dependencies(signing_test relay-keys)
gtest_discover_tests(signing_test TEST_PREFIX "signing.")

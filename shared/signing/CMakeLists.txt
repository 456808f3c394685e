# Ed25519 command signatures: the host signs every command row, the robot verifies it before it
# drives. Key files and the relay-keys tool that makes them.
add_library(relay_signing
  src/sodium_init.cpp
  src/base64.cpp
  src/key_id.cpp
  src/canonical_command.cpp
  src/command_signer.cpp
  src/signature_verifier.cpp
  src/key_files.cpp
)
add_library(relay::signing ALIAS relay_signing)
target_include_directories(relay_signing PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_signing PUBLIC relay::shared PRIVATE PkgConfig::SODIUM)

add_executable(relay-keys relay_keys_main.cpp)
target_link_libraries(relay-keys PRIVATE relay::signing relay::cli)
install(TARGETS relay-keys RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

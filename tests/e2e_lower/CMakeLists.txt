# End-to-end tests of the robot side: the real relay-lower and relay-sim-drive binaries, an
# SLCAN adapter emulated on a pseudo-terminal, and a fresh migrated database per test.
add_library(relay_e2e_lower_support STATIC
  command_issuer.cpp
  command_latency.cpp
  chart_png.cpp
  hostile_support.cpp
  lower_rig.cpp
  target_frames.cpp
  wait_for.cpp
)
target_include_directories(relay_e2e_lower_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relay_e2e_lower_support PUBLIC relay::db relay::shared relay::cli
  relay::signing PRIVATE relay::report opencv_imgcodecs)
target_compile_definitions(relay_e2e_lower_support PUBLIC
  RELAY_LOWER_BINARY="$<TARGET_FILE:relay-lower>"
  RELAY_SIM_DRIVE_BINARY="$<TARGET_FILE:relay-sim-drive>")
add_dependencies(relay_e2e_lower_support relay-lower relay-sim-drive)

add_executable(e2e_lower_tests e2e_lower_test.cpp e2e_safety_test.cpp e2e_hostile_campaign_test.cpp)
target_link_libraries(e2e_lower_tests PRIVATE relay_e2e_lower_support relay_test_database
  relay::mecanum relay::shared GTest::gtest_main)
add_dependencies(e2e_lower_tests relay-lower relay-sim-drive relay-db)
target_compile_definitions(e2e_lower_tests PRIVATE RELAY_DB_BINARY="$<TARGET_FILE:relay-db>")
# One at a time: each runs relay-lower and the drive simulator as processes, and some load the
# server on purpose (200 connection attempts, 10,000 pending rows, the hostile campaign); two of
# those side by side once held a stop behind the other's load for 5 s, which is the load, not the
# relay. The rest of the suite still runs beside them.
gtest_discover_tests(e2e_lower_tests TEST_PREFIX "e2e_lower_" DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 120 LABELS e2e RESOURCE_LOCK e2e_relay)

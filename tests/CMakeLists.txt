# Test code is compiled at -O1 in a Release build: what is under test is the libraries, built as
# the product ships them (-O3), while the test code's own speed does not matter and -O3 costs a
# quarter more compile time on its gtest-heavy files.
add_compile_options($<$<CONFIG:Release>:-O1>)

# Helpers every test folder may use: run_until for io_context loops, the laser tests' world,
# CAN and CANopen frame builders (header-only, in support/).
add_library(relay_test_support INTERFACE)
target_include_directories(relay_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(relay_test_support INTERFACE Boost::headers)

# An in-memory CAN bus with two CanTransport ends, for the drive-layer and robot-simulator tests.
add_library(relay_test_loopback INTERFACE)
target_link_libraries(relay_test_loopback INTERFACE relay_test_support relay::can)

add_subdirectory(shared)
add_subdirectory(cli)
add_subdirectory(mecanum)
add_subdirectory(db)
add_subdirectory(signing)
add_subdirectory(can)
add_subdirectory(vm)
add_subdirectory(canopen)
add_subdirectory(sim_drive)
add_subdirectory(lower)
add_subdirectory(outbox)
add_subdirectory(host)
add_subdirectory(perception)
add_subdirectory(laser)
add_subdirectory(decision)
add_subdirectory(sim)
add_subdirectory(sim_robot)
add_subdirectory(fusion)
add_subdirectory(e2e_lower)
add_subdirectory(lab)
add_subdirectory(systemd)
add_subdirectory(bench)
add_subdirectory(cell)
add_subdirectory(firmata)
add_subdirectory(conveyor)
add_subdirectory(sim_conveyor)
add_subdirectory(arm_commands)

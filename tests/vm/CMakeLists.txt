# SocketCAN tested for real: this machine's kernel has no CAN, so the test boots Debian's kernel
# under qemu, creates vcan0, runs the SocketCAN unit tests against the real kernel stack, then
# relay-socketcan-probe against the drive simulator with candump as witness.
add_executable(relay-socketcan-probe socketcan_probe.cpp)
target_link_libraries(relay-socketcan-probe PRIVATE relay::can Boost::program_options
                                                    spdlog::spdlog)

set(relay_vm_sim_args)
if(TARGET relay-sim-drive)
  set(relay_vm_sim_args --sim $<TARGET_FILE:relay-sim-drive>)
endif()

add_test(NAME vm_socketcan
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-socketcan-vm
          --probe $<TARGET_FILE:relay-socketcan-probe>
          ${relay_vm_sim_args}
          --guest-test $<TARGET_FILE:can_socketcan_test>
          --guest-test $<TARGET_FILE:can_socketcan_vcan_test>
          --cache-dir ${CMAKE_BINARY_DIR}/vm-cache
          --work-dir ${CMAKE_CURRENT_BINARY_DIR}/vm-work)
set_tests_properties(vm_socketcan PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS vm)

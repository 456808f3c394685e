# Simulated CiA 402 drives on a CAN bus, reachable over an in-memory transport (tests), an
# emulated SLCAN adapter on a pseudo-terminal, or any relay::can transport (SocketCAN in a VM).
add_library(relay_sim_drive
  src/simulated_drive.cpp
  src/drive_simulator.cpp
  src/slcan_adapter.cpp
  src/pty_link.cpp
  src/slcan_pty_bridge.cpp
  src/sim_drive_options.cpp
  src/frame_log.cpp
)
add_library(relay::sim_drive ALIAS relay_sim_drive)
target_include_directories(relay_sim_drive PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_sim_drive PUBLIC cxx_std_20)
target_link_libraries(relay_sim_drive PUBLIC relay::canopen relay::can Boost::headers spdlog::spdlog)

add_executable(relay-sim-drive src/main.cpp)
target_link_libraries(relay-sim-drive PRIVATE relay::sim_drive Boost::program_options)
install(TARGETS relay-sim-drive RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# A simulated Arduino UNO running StandardFirmata 2.5: the board as bytes in and out with servo
# horns that move in time (UnoBoardModel), and the same board on a pseudo-terminal
# (FirmataPtyBoard, on relay::sim_drive's PtyLink) for the arm's board client to open.
add_library(relay_sim_firmata
  src/servo_motion.cpp
  src/uno_board_model.cpp
  src/firmata_pty_board.cpp
)
add_library(relay::sim_firmata ALIAS relay_sim_firmata)
target_include_directories(relay_sim_firmata PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_sim_firmata PUBLIC cxx_std_20)
target_link_libraries(relay_sim_firmata PUBLIC relay::firmata PRIVATE relay::sim_drive
                      Boost::headers spdlog::spdlog)

add_executable(relay-sim-firmata src/main.cpp)
target_link_libraries(relay-sim-firmata PRIVATE relay::sim_firmata Boost::program_options)
install(TARGETS relay-sim-firmata RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

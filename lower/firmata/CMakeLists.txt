# StandardFirmata over a serial line: the Firmata 2.x codec for both ends of the line (pure, no
# I/O) and FirmataBoard, the arm's board client on a boost::asio::io_context. Runs on the arm's
# lower computer: never links OpenCV.
add_library(relay_firmata
  src/protocol.cpp
  src/decode_error.cpp
  src/frame_splitter.cpp
  src/board_messages.cpp
  src/host_messages.cpp
  src/stream_decoder.cpp
  src/serial_line.cpp
  src/firmata_board.cpp
)
add_library(relay::firmata ALIAS relay_firmata)
target_include_directories(relay_firmata PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_firmata PUBLIC cxx_std_20)
target_link_libraries(relay_firmata PUBLIC relay::shared Boost::headers spdlog::spdlog)

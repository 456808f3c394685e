# CAN transports: SocketCAN and SLCAN behind relay::can::CanTransport.
add_library(relay_can
  src/can_frame.cpp
  src/slcan_codec.cpp
  src/slcan_receiver.cpp
  src/slcan_transport.cpp
  src/socketcan_frame.cpp
  src/socketcan_transport.cpp
  src/transport_factory.cpp
)
add_library(relay::can ALIAS relay_can)
target_include_directories(relay_can PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_can PUBLIC cxx_std_20)
target_link_libraries(relay_can PUBLIC relay::shared Boost::headers spdlog::spdlog Threads::Threads)

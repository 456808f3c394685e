# CANopen master for CiA 402 drives: pure CiA 301/402 frame codecs, the master's services
# (SdoClient, HeartbeatConsumer, EmcyHandler, Cia402StateMachine; time passed in, no timers) and
# Cia402Drive / DriveBus, which run them on a boost::asio::io_context.
add_library(relay_canopen
  src/frame_error.cpp
  src/nmt.cpp
  src/sdo.cpp
  src/emcy.cpp
  src/pdo.cpp
  src/cia402.cpp
  src/drive_status.cpp
  src/sdo_client.cpp
  src/heartbeat_consumer.cpp
  src/emcy_handler.cpp
  src/cia402_state_machine.cpp
  src/cia402_drive.cpp
  src/drive_bus.cpp
)
add_library(relay::canopen ALIAS relay_canopen)
target_include_directories(relay_canopen PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_canopen PUBLIC cxx_std_20)
target_link_libraries(relay_canopen PUBLIC relay::can Boost::headers spdlog::spdlog)

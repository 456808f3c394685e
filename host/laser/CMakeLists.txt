# Hokuyo UST-10LX over SCIP 2.0: a pure codec shared with the simulator, and an Asio client.
add_library(relay_laser
  src/scip_codec.cpp
  src/scip_reply_framer.cpp
  src/sensor_clock_estimator.cpp
  src/laser_scan.cpp
  src/scip_client.cpp
  src/coroutine_errors.cpp
)
add_library(relay::laser ALIAS relay_laser)
target_include_directories(relay_laser PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(relay_laser PUBLIC cxx_std_20)
target_link_libraries(relay_laser PUBLIC relay::shared Boost::headers spdlog::spdlog Threads::Threads)

add_subdirectory(can)
add_subdirectory(canopen)
add_subdirectory(firmata)

# The lower computer: command polling, validation, acks, watchdog. Never links OpenCV.
add_library(relay_lower
  src/checked_time.cpp
  src/command_cursor.cpp
  src/command_fetcher.cpp
  src/command_validator.cpp
  src/command_selector.cpp
  src/command_store.cpp
  src/fetched_row.cpp
  src/login_check.cpp
  src/number_text.cpp
  src/quoted_text.cpp
  src/seq_ranges.cpp
  src/drive_bus_output.cpp
  src/lower_config.cpp
  src/lower_daemon.cpp
  src/record_writer.cpp
  src/wheel_odometry.cpp
)
add_library(relay::lower ALIAS relay_lower)
target_include_directories(relay_lower PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_lower PUBLIC relay::shared relay::db relay::mecanum relay::canopen
  relay::cli relay::signing Boost::headers Threads::Threads PRIVATE spdlog::spdlog
  nlohmann_json::nlohmann_json)

add_executable(relay-lower relay_lower_main.cpp)
target_link_libraries(relay-lower PRIVATE relay::lower relay::can relay::canopen relay::cli spdlog::spdlog)
install(TARGETS relay-lower RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

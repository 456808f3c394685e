add_subdirectory(outbox)
add_subdirectory(perception)
add_subdirectory(laser)
add_subdirectory(decision)
add_subdirectory(fusion)
add_subdirectory(conveyor)

# The host computer's daemon: laser, decisions, command writer, over the outbox.
add_library(relay_host
  src/command_writer.cpp
  src/host_daemon.cpp
  src/host_config.cpp
  src/camera_pipeline.cpp
)
add_library(relay::host ALIAS relay_host)
target_include_directories(relay_host PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_host PUBLIC relay::outbox relay::laser relay::decision relay::fusion
  relay::perception relay::cli PRIVATE spdlog::spdlog)

add_executable(relay-host relay_host_main.cpp)
target_link_libraries(relay-host PRIVATE relay::host relay::bench_perception relay::signing
  relay::cli spdlog::spdlog)
install(TARGETS relay-host RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

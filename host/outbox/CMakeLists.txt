# The host's write path: a bounded queue drained by one writer thread; sensor rows with COPY
# batches, commands through the database's seq allocation, signed.
add_library(relay_outbox src/outbox.cpp src/command_issuer.cpp src/host_run.cpp)
add_library(relay::outbox ALIAS relay_outbox)
target_include_directories(relay_outbox PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_outbox PUBLIC relay::db relay::shared relay::signing Threads::Threads
  PRIVATE spdlog::spdlog)

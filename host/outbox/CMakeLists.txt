# The host's write path: a bounded queue drained by one writer thread with COPY batches.
add_library(relay_outbox src/outbox.cpp)
add_library(relay::outbox ALIAS relay_outbox)
target_include_directories(relay_outbox PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_outbox PUBLIC relay::db relay::shared Threads::Threads
  PRIVATE spdlog::spdlog)

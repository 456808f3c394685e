#pragma once

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <functional>

namespace relay::test {

// Runs the io_context until the condition holds or a generous safety deadline passes. The
// deadline only keeps a broken build from hanging CI; tests assert on the condition, never on
// how long it took.
inline bool run_until(boost::asio::io_context& io, const std::function<bool()>& condition,
                      std::chrono::milliseconds deadline = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  if (io.stopped()) io.restart();
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    io.run_one_for(std::chrono::milliseconds(10));
    if (io.stopped()) io.restart();
  }
  return true;
}

// Lets simulated time pass with the io_context running (e.g. to see that nothing happens).
inline void run_for(boost::asio::io_context& io, std::chrono::milliseconds duration) {
  if (io.stopped()) io.restart();
  io.run_for(duration);
  if (io.stopped()) io.restart();
}

}  // namespace relay::test

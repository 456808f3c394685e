#pragma once

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <functional>
#include <thread>

namespace relay::test {

// Runs the io_context until the condition holds or a generous safety deadline passes. The
// deadline only keeps a broken build from hanging CI; tests assert on the condition, never on
// how long it took. When the io_context has no work (the awaited event comes from a peer thread
// or process), it yields a millisecond instead of spinning.
inline bool run_until(boost::asio::io_context& io, const std::function<bool()>& condition,
                      std::chrono::milliseconds deadline = std::chrono::seconds(20)) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    if (io.stopped()) io.restart();
    if (io.run_one_for(std::chrono::milliseconds(10)) == 0 && io.stopped()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return true;
}

// Lets the given time pass with the io_context running, whether or not it has work meanwhile
// (e.g. to see that nothing happens, or for a peer's timer to fire).
inline void run_for(boost::asio::io_context& io, std::chrono::milliseconds duration) {
  const auto end = std::chrono::steady_clock::now() + duration;
  for (auto now = std::chrono::steady_clock::now(); now < end;
       now = std::chrono::steady_clock::now()) {
    if (io.stopped()) io.restart();
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - now);
    if (io.run_for(std::min(left, std::chrono::milliseconds(10))) == 0 && io.stopped()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  if (io.stopped()) io.restart();
}

}  // namespace relay::test

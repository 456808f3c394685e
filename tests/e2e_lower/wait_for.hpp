#pragma once

#include <chrono>
#include <functional>
#include <type_traits>

namespace relay::e2e {

// How often a wait looks again: short against the daemons' 100 ms periods, long enough not to
// load a shared machine with queries.
inline constexpr std::chrono::milliseconds kWaitStep{10};

// Polls `condition` until it holds (true) or `limit` has passed (false). The limit is a safety
// net for a loaded machine, never an assertion on speed: a test waits for the event that shows
// the system had its chance, then asserts on what happened.
bool wait_for(const std::function<bool()>& condition, std::chrono::milliseconds limit,
              std::chrono::milliseconds step = kWaitStep);

// The same for a probe that returns something testable as a bool (an optional, a count): its
// first value that tests true, or the last one seen when `limit` passed.
template <typename Probe>
std::invoke_result_t<Probe&> wait_for_value(Probe probe, std::chrono::milliseconds limit,
                                            std::chrono::milliseconds step = kWaitStep) {
  std::invoke_result_t<Probe&> value{};
  wait_for(
      [&] {
        value = probe();
        return static_cast<bool>(value);
      },
      limit, step);
  return value;
}

}  // namespace relay::e2e

#pragma once

#include <chrono>
#include <cstdint>

#include "relay/command.hpp"

namespace relay::lower::test {

// A fixed "now" in 2027, far from both ends of the clock, that the validator and selector tests
// issue their rows around.
inline const TimePoint kNow = TimePoint(std::chrono::seconds(1'800'000'000));

// A time point from the microseconds since the epoch that the fetch statement sends.
inline TimePoint at_us(std::int64_t us) {
  return TimePoint(std::chrono::microseconds(us));
}

}  // namespace relay::lower::test

#include "relay/lower/checked_time.hpp"

#include <algorithm>
#include <limits>

namespace relay::lower {

std::optional<std::chrono::microseconds> checked_difference(TimePoint later, TimePoint earlier) {
  std::int64_t us = 0;
  if (__builtin_sub_overflow(later.time_since_epoch().count(), earlier.time_since_epoch().count(),
                             &us)) {
    return std::nullopt;
  }
  return std::chrono::microseconds(us);
}

std::chrono::microseconds lease_remaining(TimePoint expires_at, TimePoint db_now,
                                          std::chrono::microseconds max_lease) {
  const std::chrono::microseconds zero{0};
  const std::chrono::microseconds bound = std::max(zero, max_lease);
  const std::optional<std::chrono::microseconds> left = checked_difference(expires_at, db_now);
  if (!left) {
    // Out of int64 range: either far in the future (clamped to the bound) or far in the past.
    return expires_at > db_now ? bound : zero;
  }
  return std::clamp(*left, zero, bound);
}

std::chrono::steady_clock::time_point deadline_after(std::chrono::steady_clock::time_point start,
                                                     std::chrono::microseconds lease) {
  using Duration = std::chrono::steady_clock::duration;
  using Rep = Duration::rep;
  // Microseconds to the steady clock's ticks (nanoseconds here) with an overflow check: the
  // multiplication is where the old lease deadline wrapped.
  constexpr Rep kTicksPerUs =
      std::chrono::duration_cast<Duration>(std::chrono::microseconds(1)).count();
  Rep ticks = 0;
  Rep end = 0;
  if (__builtin_mul_overflow(static_cast<Rep>(lease.count()), kTicksPerUs, &ticks) ||
      __builtin_add_overflow(start.time_since_epoch().count(), ticks, &end)) {
    return lease.count() < 0 ? std::chrono::steady_clock::time_point::min()
                             : std::chrono::steady_clock::time_point::max();
  }
  return std::chrono::steady_clock::time_point(Duration(end));
}

}  // namespace relay::lower

#pragma once

#include <chrono>
#include <cstdint>
#include <optional>

#include "relay/command.hpp"

namespace relay::lower {

// Time arithmetic on values a database row may hold. A timestamptz spans 4713 BC to 294276 AD,
// so the difference of two of them can exceed int64 microseconds, and std::chrono wraps
// silently (undefined behaviour, in practice a negative lifetime that passes every check).
// These report overflow instead.

// later - earlier, or empty when it does not fit in int64 microseconds.
std::optional<std::chrono::microseconds> checked_difference(TimePoint later, TimePoint earlier);

// How long a command accepted at `db_now` may drive: expires_at - db_now, clamped to
// [0, max_lease]. Never overflows whatever the times, so a lease can never be longer than
// max_lease (the validator's max_lifetime) on any row.
std::chrono::microseconds lease_remaining(TimePoint expires_at, TimePoint db_now,
                                          std::chrono::microseconds max_lease);

// A steady-clock deadline `lease` after `start`, saturating instead of wrapping.
std::chrono::steady_clock::time_point deadline_after(std::chrono::steady_clock::time_point start,
                                                     std::chrono::microseconds lease);

}  // namespace relay::lower

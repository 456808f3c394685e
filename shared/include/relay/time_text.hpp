#pragma once

#include <string>

#include "relay/command.hpp"

namespace relay {

// "2026-12-14 04:45:40.123456+00": the timestamptz text PostgreSQL reads back exactly, for
// parameters and COPY data.
std::string to_timestamptz(TimePoint t);

inline TimePoint now_us() {
  return std::chrono::time_point_cast<std::chrono::microseconds>(Clock::now());
}

}  // namespace relay

#pragma once

// Plain CAN frames of any format (standard or extended, data or remote) for tests: what the
// tests of relay::can use, and what can_frames.hpp builds its CANopen frames on. Needs only the
// frame type, not relay::canopen.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "relay/can/can_frame.hpp"

namespace relay::test {

// A data frame with exactly these bytes (dlc = their count, at most 8).
inline can::CanFrame data_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes,
                                bool extended = false) {
  can::CanFrame frame;
  frame.id = id;
  frame.extended = extended;
  frame.dlc = static_cast<std::uint8_t>(std::min<std::size_t>(bytes.size(), 8));
  std::copy_n(bytes.begin(), frame.dlc, frame.data.begin());
  return frame;
}

// A remote (RTR) frame asking for `dlc` bytes.
inline can::CanFrame remote_frame(std::uint32_t id, std::uint8_t dlc, bool extended = false) {
  can::CanFrame frame;
  frame.id = id;
  frame.extended = extended;
  frame.remote = true;
  frame.dlc = dlc;
  return frame;
}

}  // namespace relay::test

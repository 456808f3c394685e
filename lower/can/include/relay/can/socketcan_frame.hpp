#pragma once

// Conversion between CanFrame and the kernel's struct can_frame (linux/can.h). Pure functions, so
// the flag handling is unit-tested on machines whose kernel has no CAN support.

#include <linux/can.h>

#include <cstdint>
#include <string>

#include "relay/can/can_frame.hpp"

namespace relay::can {

// Sets CAN_EFF_FLAG / CAN_RTR_FLAG from the frame; throws std::invalid_argument for an id that does
// not fit the format or dlc > 8 (a caller bug, not a bus condition).
::can_frame to_socketcan_frame(const CanFrame& frame);

struct SocketCanReceived {
  enum class Kind : std::uint8_t {
    kFrame,       // frame is set
    kErrorFrame,  // CAN_ERR_FLAG: error_class holds the CAN_ERR_* class bits of can_id
    kInvalid,     // len > 8: not a classic frame
  };
  Kind kind = Kind::kFrame;
  CanFrame frame{};
  std::uint32_t error_class = 0;
};

SocketCanReceived from_socketcan_frame(const ::can_frame& kernel_frame);

// "bus-off, controller problem (rx overflow)" for logs and on_error.
std::string describe_error_frame(const ::can_frame& kernel_frame);

}  // namespace relay::can

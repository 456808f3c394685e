#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/frame_error.hpp"

namespace relay::canopen {

// Emergency object (CiA 301): COB-ID 0x080 + node, 8 bytes = error code (u16 LE), error
// register (0x1001), 5 manufacturer-specific bytes. Error code 0x0000 announces that the
// device has left its error state ("error reset or no error").
struct EmcyMessage {
  std::uint8_t node_id = 0;
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> manufacturer{};

  bool is_error_reset() const { return error_code == 0x0000; }
};

// Throws std::invalid_argument for an invalid node id.
can::CanFrame make_emcy(const EmcyMessage& message);
// An error unless COB-ID 0x081..0x0FF and dlc 8 (0x080 is SYNC, not an EMCY).
FrameResult<EmcyMessage> parse_emcy(const can::CanFrame& frame);

// Readable text for an emergency error code: the exact CiA 301 / CiA 402 meaning when known
// ("DC link over-voltage"), else the name of its class from the high byte(s) ("voltage").
std::string_view emcy_error_description(std::uint16_t error_code);

}  // namespace relay::canopen

#pragma once

#include <cstdint>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/frame_error.hpp"

namespace relay::canopen::detail {

// The checks every node-addressed decoder starts with: a standard data frame of the expected
// length whose COB-ID is function_code + a node id in 1..127. Returns that node id.
inline FrameResult<std::uint8_t> node_of_data_frame(const can::CanFrame& frame,
                                                    std::uint32_t function_code, std::uint8_t dlc) {
  if (frame.extended) return Unexpected(FrameError::kExtendedId);
  if (frame.remote) return Unexpected(FrameError::kRemoteFrame);
  const std::optional<std::uint8_t> node = node_of(frame.id, function_code);
  if (!node) return Unexpected(FrameError::kWrongCobId);
  if (frame.dlc != dlc) return Unexpected(FrameError::kWrongLength);
  return *node;
}

}  // namespace relay::canopen::detail

#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/frame_error.hpp"

namespace relay::canopen::detail {

// The encoders' precondition: a frame addressed to a node needs an id in 1..127 (0 only where the
// service has a broadcast, which the caller allows). A programming error, so it throws.
inline void require_node(std::uint8_t node_id, const char* what, bool allow_broadcast = false) {
  if (node_id == 0 && allow_broadcast) return;
  if (!is_valid_node_id(node_id)) {
    throw std::invalid_argument(std::string(what) + ": node id " + std::to_string(node_id) +
                                " is outside 1..127");
  }
}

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

#pragma once

#include <cstdint>
#include <string_view>

#include "relay/expected.hpp"

namespace relay::canopen {

// Why a received frame is not the CANopen message a decoder was asked for. Every parse_* of
// this library returns Expected<T, FrameError>: a frame from another service, a short frame or a
// garbled one is an ordinary event on a real bus, not an exception.
enum class FrameError : std::uint8_t {
  kExtendedId,        // 29-bit identifier; CANopen's predefined set is 11-bit
  kRemoteFrame,       // RTR: carries no data
  kWrongCobId,        // another function code, or node 0 / above 127 in the COB-ID
  kWrongLength,       // dlc is not the one the message has
  kBadCommand,        // unknown NMT command / SDO command specifier
  kUnknownState,      // heartbeat byte that is no NMT state
  kNodeIdOutOfRange,  // NMT command addressing a node above 127
};

std::string_view to_string(FrameError error);

template <typename T>
using FrameResult = Expected<T, FrameError>;

}  // namespace relay::canopen

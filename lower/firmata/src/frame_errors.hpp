#pragma once

// The decode errors both roles' message decoders report for a frame they split correctly but
// cannot read: what is in it is wrong, or it is a message this side never receives.

#include <cstddef>
#include <string_view>

#include "relay/firmata/decode_error.hpp"
#include "relay/firmata/frame_splitter.hpp"
#include "relay/firmata/protocol.hpp"

namespace relay::firmata::detail {

inline DecodeError frame_error(DecodeErrorCode code, const Frame& frame, std::string_view detail) {
  const bool sysex = frame.command == kStartSysex && !frame.data.empty();
  return DecodeError{code, frame.command, sysex ? frame.data.front() : kNoSysexId,
                     sysex ? frame.data.size() - 1 : frame.data.size(), detail};
}

inline DecodeError malformed_frame(const Frame& frame, std::string_view detail) {
  return frame_error(DecodeErrorCode::kMalformedMessage, frame, detail);
}

inline DecodeError unexpected_frame(const Frame& frame) {
  return frame_error(DecodeErrorCode::kUnexpectedMessage, frame, {});
}

}  // namespace relay::firmata::detail

#include "relay/canopen/frame_error.hpp"

namespace relay::canopen {

std::string_view to_string(FrameError error) {
  switch (error) {
    case FrameError::kExtendedId:
      return "extended identifier";
    case FrameError::kRemoteFrame:
      return "remote frame";
    case FrameError::kWrongCobId:
      return "COB-ID of another function code or node";
    case FrameError::kWrongLength:
      return "wrong data length";
    case FrameError::kBadCommand:
      return "unknown command specifier";
    case FrameError::kUnknownState:
      return "unknown NMT state";
    case FrameError::kNodeIdOutOfRange:
      return "node id above 127";
  }
  return "unknown frame error";
}

}  // namespace relay::canopen

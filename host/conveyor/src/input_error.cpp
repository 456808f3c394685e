#include "relay/conveyor/input_error.hpp"

namespace relay::conveyor {

std::string_view to_string(InputErrorCode code) {
  switch (code) {
    case InputErrorCode::kEmptyFrame:
      return "empty_frame";
    case InputErrorCode::kWrongFrameType:
      return "wrong_frame_type";
    case InputErrorCode::kFrameTooSmall:
      return "frame_too_small";
    case InputErrorCode::kFrameSizeChanged:
      return "frame_size_changed";
    case InputErrorCode::kTimeNotFinite:
      return "time_not_finite";
    case InputErrorCode::kTimeNotIncreasing:
      return "time_not_increasing";
  }
  return "unknown";
}

}  // namespace relay::conveyor

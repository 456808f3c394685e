#include "relay/movement_mode.hpp"

namespace relay {

std::string_view to_string(MovementMode mode) {
  switch (mode) {
    case MovementMode::kForward:
      return "forward";
    case MovementMode::kBackward:
      return "backward";
    case MovementMode::kLeft:
      return "left";
    case MovementMode::kRight:
      return "right";
    case MovementMode::kLeftForward:
      return "left_forward";
    case MovementMode::kRightBackward:
      return "right_backward";
    case MovementMode::kRightForward:
      return "right_forward";
    case MovementMode::kLeftBackward:
      return "left_backward";
    case MovementMode::kClockwise:
      return "clockwise";
    case MovementMode::kAnticlockwise:
      return "anticlockwise";
    case MovementMode::kStop:
      return "stop";
  }
  return "unknown";
}

std::optional<MovementMode> parse_movement_mode(std::string_view text) {
  for (MovementMode mode : kAllMovementModes) {
    if (to_string(mode) == text) return mode;
  }
  return std::nullopt;
}

}  // namespace relay

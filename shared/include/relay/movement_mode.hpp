#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace relay {

// The multi-mode movement table of the Mecanum platform (mobile-robot paper, Table 1).
enum class MovementMode {
  kForward,
  kBackward,
  kLeft,           // left straight
  kRight,          // right straight
  kLeftForward,    // left anterior 45 degrees
  kRightBackward,  // right back 45 degrees
  kRightForward,   // right anterior 45 degrees
  kLeftBackward,   // left back 45 degrees
  kClockwise,
  kAnticlockwise,
  kStop,
};

inline constexpr std::array<MovementMode, 11> kAllMovementModes = {
    MovementMode::kForward,       MovementMode::kBackward,     MovementMode::kLeft,
    MovementMode::kRight,         MovementMode::kLeftForward,  MovementMode::kRightBackward,
    MovementMode::kRightForward,  MovementMode::kLeftBackward, MovementMode::kClockwise,
    MovementMode::kAnticlockwise, MovementMode::kStop,
};

// The spelling stored in the `commands.mode` column.
std::string_view to_string(MovementMode mode);
std::optional<MovementMode> parse_movement_mode(std::string_view text);

}  // namespace relay

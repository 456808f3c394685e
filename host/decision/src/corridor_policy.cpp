#include "relay/decision/corridor_policy.hpp"

#include <cmath>
#include <limits>
#include <optional>

namespace relay::decision {

CorridorPolicy::CorridorPolicy(PlatformConfig platform, CorridorConfig config)
    : platform_(platform), config_(config) {}

Decision CorridorPolicy::decide(const RangeScan& scan) const {
  Decision decision;
  const double half_corridor_mm = platform_.width_mm / 2.0 + config_.side_margin_mm;
  std::optional<ObstaclePoint> blocking;  // smallest d2 inside the corridor
  double left_clearance_mm = std::numeric_limits<double>::infinity();
  double right_clearance_mm = std::numeric_limits<double>::infinity();

  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!scan.is_valid(i)) continue;
    ++decision.explanation.valid_beams;
    const ObstaclePoint p =
        locate(platform_, i, static_cast<double>(scan.ranges_mm[i]), scan.angle_rad(i));
    if (p.d2_mm < 0.0) continue;
    const double from_front_mm = std::hypot(p.d2_mm, p.y_mm);
    if (p.y_mm > 0.0) {
      left_clearance_mm = std::min(left_clearance_mm, from_front_mm);
    } else if (p.y_mm < 0.0) {
      right_clearance_mm = std::min(right_clearance_mm, from_front_mm);
    }
    if (p.d1_mm <= half_corridor_mm && (!blocking || p.d2_mm < blocking->d2_mm)) blocking = p;
  }
  decision.explanation.obstacle = blocking;

  const auto decide_as = [&](relay::MovementMode mode, const char* rule) {
    return decided(decision, mode, rule, platform_);
  };

  if (decision.explanation.valid_beams == 0) {
    return decide_as(relay::MovementMode::kStop, "no_valid_beam");
  }
  if (!blocking) return decide_as(relay::MovementMode::kForward, "corridor.clear");
  if (blocking->d2_mm <= config_.back_mm) {
    return decide_as(relay::MovementMode::kBackward, "corridor.back");
  }
  if (blocking->d2_mm <= config_.turn_mm) {
    // Ties go counter-clockwise, as the paper's rule does for an obstacle dead ahead.
    if (left_clearance_mm >= right_clearance_mm) {
      return decide_as(relay::MovementMode::kAnticlockwise, "corridor.turn_anticlockwise");
    }
    return decide_as(relay::MovementMode::kClockwise, "corridor.turn_clockwise");
  }
  return decide_as(relay::MovementMode::kForward, "corridor.forward");
}

}  // namespace relay::decision

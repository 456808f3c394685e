#include "relay/decision/obstacle_avoidance.hpp"

#include <cmath>
#include <optional>

namespace relay::decision {
namespace {
// theta of a point dead ahead is 90 up to rounding of atan2 and the degree conversion; the
// paper puts 90 on the counter-clockwise side, so the comparison must not depend on that last bit.
constexpr double kThetaToleranceDeg = 1e-9;
}  // namespace

ObstacleAvoidance::ObstacleAvoidance(PlatformConfig platform, PaperThresholds thresholds)
    : platform_(platform), thresholds_(thresholds) {}

Decision ObstacleAvoidance::decide(const RangeScan& scan) const {
  Decision decision;
  std::optional<ObstaclePoint> nearest;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!scan.is_valid(i)) continue;
    ++decision.explanation.valid_beams;
    const ObstaclePoint p =
        locate(platform_, i, static_cast<double>(scan.ranges_mm[i]), scan.angle_rad(i));
    if (p.d2_mm < 0.0) continue;  // beside or behind the front edge: not "in front"
    if (!nearest || p.range_mm < nearest->range_mm) nearest = p;
  }
  decision.explanation.obstacle = nearest;

  const auto decide_as = [&](relay::MovementMode mode, const char* rule) {
    return decided(decision, mode, rule, platform_);
  };

  if (decision.explanation.valid_beams == 0) {
    return decide_as(relay::MovementMode::kStop, "no_valid_beam");
  }
  if (!nearest) return decide_as(relay::MovementMode::kForward, "no_obstacle_ahead");
  if (nearest->d1_mm > thresholds_.lateral_mm) {
    return decide_as(relay::MovementMode::kForward, "paper.d1_clear");
  }
  if (nearest->d2_mm <= thresholds_.back_mm) {
    return decide_as(relay::MovementMode::kBackward, "paper.d2_back");
  }
  if (nearest->d2_mm <= thresholds_.turn_mm) {
    if (nearest->theta_deg <= thresholds_.right_side_max_deg + kThetaToleranceDeg) {
      return decide_as(relay::MovementMode::kAnticlockwise, "paper.theta_anticlockwise");
    }
    return decide_as(relay::MovementMode::kClockwise, "paper.theta_clockwise");
  }
  return decide_as(relay::MovementMode::kForward, "paper.d2_far");
}

}  // namespace relay::decision

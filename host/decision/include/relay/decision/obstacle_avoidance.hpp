#pragma once

#include "relay/decision/avoidance_policy.hpp"

namespace relay::decision {

struct PaperThresholds {
  double lateral_mm = 500.0;         // d1 above this: the obstacle is beside the path, go on
  double back_mm = 450.0;            // d2 at or below this: too close, back off
  double turn_mm = 1100.0;           // d2 in (back, turn]: turn away; above: go on
  double right_side_max_deg = 90.0;  // theta at or below: obstacle on the right or dead ahead
};

// The rule of the mobile-robot paper, section 5 / Fig. 18, on the nearest valid return that lies
// ahead of the platform's front edge (d2 >= 0):
//   d1 > 500                -> forward            rule "paper.d1_clear"
//   d2 <= 450               -> backward           rule "paper.d2_back"
//   450 < d2 <= 1100:
//       theta <= 90         -> anticlockwise      rule "paper.theta_anticlockwise"
//       theta >  90         -> clockwise          rule "paper.theta_clockwise"
//   d2 > 1100               -> forward            rule "paper.d2_far"
// theta <= 90 means the obstacle is on the right (or straight ahead), so the counter-clockwise
// turn of the paper turns the platform away from it; theta > 90 (left) turns clockwise, also
// away. That reading is the only one under which both branches avoid the obstacle.
// Beyond the paper: valid returns but none ahead -> forward ("no_obstacle_ahead"); no valid
// return at all (empty scan, every value an error code) -> stop ("no_valid_beam"), because a
// blind sensor is not evidence of free space.
class ObstacleAvoidance final : public AvoidancePolicy {
 public:
  explicit ObstacleAvoidance(PlatformConfig platform = {}, PaperThresholds thresholds = {});
  Decision decide(const RangeScan& scan) const override;
  std::string_view name() const override { return "paper"; }

  const PlatformConfig& platform() const { return platform_; }
  const PaperThresholds& thresholds() const { return thresholds_; }

 private:
  PlatformConfig platform_;
  PaperThresholds thresholds_;
};

}  // namespace relay::decision

#pragma once

#include "relay/decision/avoidance_policy.hpp"

namespace relay::decision {

struct CorridorConfig {
  double side_margin_mm = 100.0;  // added to each side of the platform's width
  double back_mm = 450.0;         // nearest blocking point at or below: back off
  double turn_mm = 1100.0;        // nearest blocking point at or below: turn to the freer side
};

// Looks at every valid return inside the corridor the platform sweeps when driving forward
// (|y| <= width/2 + margin, ahead of the front edge), not only at the single nearest return:
// a far point straight ahead outranks a near one beside the path.
//   nothing in the corridor          -> forward        "corridor.clear"
//   nearest d2 <= back               -> backward       "corridor.back"
//   nearest d2 <= turn               -> turn towards the side (left/right half of the front
//                                       sector) whose nearest return is farther:
//                                       left  -> anticlockwise "corridor.turn_anticlockwise",
//                                       right -> clockwise     "corridor.turn_clockwise"
//   otherwise                        -> forward        "corridor.forward"
//   no valid return at all           -> stop           "no_valid_beam"
class CorridorPolicy final : public AvoidancePolicy {
 public:
  explicit CorridorPolicy(PlatformConfig platform = {}, CorridorConfig config = {});
  Decision decide(const RangeScan& scan) const override;
  std::string_view name() const override { return "corridor"; }

 private:
  PlatformConfig platform_;
  CorridorConfig config_;
};

}  // namespace relay::decision

#pragma once

// Target approach on top of obstacle avoidance. The mobile-robot paper fuses the Kinect's target
// recognition with the laser's avoidance; here the laser's rule keeps priority and the target only
// steers the motions the laser allows:
//   obstacle decision is not forward               -> that decision   "obstacle.<its rule>"
//   no observation / target not recognized         -> obstacle's      "fusion.no_target"
//   observation older than max_observation_age     -> obstacle's      "fusion.stale_target"
//   range known and range_mm <= stop_distance_mm   -> stop            "fusion.stop_at_target"
//   |bearing| > deadband_deg                        -> turn toward it  "fusion.turn_to_target"
//                                                     (left: anticlockwise, right: clockwise)
//   otherwise                                      -> forward         "fusion.approach_target"
// Stop comes before turn: at the stop distance the robot has arrived whatever the bearing.
// A target without a range is approached (the laser still guards the path).
// Pure: the caller passes `now`, so a recorded run decides the same way again.
#include <chrono>
#include <optional>

#include "relay/decision/decision.hpp"
#include "relay/fusion/approach_decision.hpp"
#include "relay/perception/target_observation.hpp"

namespace relay::fusion {

struct ApproachConfig {
  double deadband_deg = 5.0;        // |bearing| at or below: straight ahead
  double stop_distance_mm = 600.0;  // range at or below: arrived
  // Observations older than this (or this far in the future, clock skew) are ignored.
  std::chrono::milliseconds max_observation_age{500};
  double approach_speed_mps = 0.2;  // mode commands: the paper's platform speed
  double turn_speed_mps = 0.2;      // mode commands: wheel speed while turning
  // Twist output instead of movement modes for the target rules.
  bool twist_output = false;
  double max_vx_mps = 0.2;
  double max_wz_radps = 0.6;
  double wz_per_bearing_rad = 1.5;  // proportional turn rate, rad/s per rad of bearing
  // Beyond the deadband and above this bearing the twist turns on the spot.
  double turn_in_place_deg = 20.0;
  // vx falls linearly to 0 over this distance before the stop distance.
  double slow_down_mm = 600.0;
};

class TargetApproachPolicy {
 public:
  // Throws std::invalid_argument for a negative deadband, stop distance, age, speed or gain.
  explicit TargetApproachPolicy(ApproachConfig config = {});

  ApproachDecision decide(const relay::decision::Decision& obstacle,
                          const std::optional<relay::perception::TargetObservation>& target,
                          std::chrono::system_clock::time_point now) const;

  const ApproachConfig& config() const { return config_; }

 private:
  ApproachConfig config_;
};

}  // namespace relay::fusion

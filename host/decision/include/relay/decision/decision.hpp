#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "relay/movement_mode.hpp"

namespace relay::decision {

// The platform of the mobile-robot paper (section 5): 600 x 450 mm, driven at 0.2 m/s, with the
// laser at the middle of the front edge. Base frame REP-103: origin at the platform centre,
// x forward, y left, yaw counter-clockwise.
struct PlatformConfig {
  double length_mm = 600.0;
  double width_mm = 450.0;
  double speed_mps = 0.2;
  double laser_x_mm = 300.0;
  double laser_y_mm = 0.0;
  double laser_yaw_rad = 0.0;
};

// Where one beam's return lies relative to the platform, in the paper's terms.
//   d1_mm: lateral distance, |y| of the point from the platform's longitudinal centre line;
//   d2_mm: longitudinal distance, how far the point is ahead of the platform's front edge;
//   theta_deg: the angle "in front of the platform", measured counter-clockwise from the
//          platform's right side (-y) to the point as seen from the middle of the front edge:
//          0 = abeam on the right, 90 = dead ahead, 180 = abeam on the left.
// With the default mounting (laser at the front-edge centre, facing forward) d1 = r |sin a| and
// d2 = r cos a for beam angle a: exactly the paper's "known oblique length and angle".
struct ObstaclePoint {
  std::size_t beam_index = 0;
  double range_mm = 0.0;
  double beam_angle_rad = 0.0;
  double x_mm = 0.0;  // base frame
  double y_mm = 0.0;
  double d1_mm = 0.0;
  double d2_mm = 0.0;
  double theta_deg = 0.0;
};

// Which rule fired and on what numbers, so the command row can say why the robot moved.
struct DecisionExplanation {
  std::string rule;                       // e.g. "paper.d2_back"; stable ids, see the policies
  std::optional<ObstaclePoint> obstacle;  // the beam the rule looked at, if any
  std::size_t valid_beams = 0;
  std::string to_string() const;
};

struct Decision {
  relay::MovementMode mode = relay::MovementMode::kStop;
  double speed_mps = 0.0;
  DecisionExplanation explanation;
};

// `decision` finished with the mode a rule chose: moving at the platform's speed, or standing
// for kStop. Every policy ends its decide() this way.
Decision decided(Decision decision, relay::MovementMode mode, const char* rule,
                 const PlatformConfig& platform);

// Places beam `index` (range, angle in the sensor frame) relative to the platform.
ObstaclePoint locate(const PlatformConfig& platform, std::size_t index, double range_mm,
                     double beam_angle_rad);

}  // namespace relay::decision

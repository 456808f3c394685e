#pragma once

#include "relay/command.hpp"

namespace relay::mecanum {

// Planar pose of the platform in the odometry frame (REP-103: x forward at start, y left,
// theta counter-clockwise), theta wrapped to (-pi, pi].
struct Pose2d {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

// Dead reckoning from body twists (e.g. MecanumKinematics::forward of the measured wheel rpm).
class Odometry {
 public:
  explicit Odometry(const Pose2d& start = {}) : pose_(start) {}

  // Integrates a body twist held constant for dt_s, exactly along the arc (not Euler), so
  // the result does not depend on how the same motion is split into steps. Returns false and
  // leaves the pose untouched when the twist or dt is NaN/inf or dt is negative.
  bool integrate(const Twist& body_twist, double dt_s);

  const Pose2d& pose() const { return pose_; }
  void reset(const Pose2d& pose = {}) { pose_ = pose; }

 private:
  Pose2d pose_;
};

}  // namespace relay::mecanum

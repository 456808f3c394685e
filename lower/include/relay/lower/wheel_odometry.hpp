#pragma once

#include <array>
#include <chrono>
#include <optional>

#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/mecanum/odometry.hpp"

namespace relay::lower {

// Dead reckoning from the drives' velocity reports. The four wheels report one by one, so the
// platform's twist is the forward kinematics of each wheel's latest speed, held until the next
// report (zero-order hold) and integrated along the arc. Nothing moves the pose until every
// wheel has reported once.
class WheelOdometry {
 public:
  using Clock = std::chrono::steady_clock;

  explicit WheelOdometry(mecanum::MecanumKinematics kinematics);

  // wheel 1..4 (motor order of the Mecanum table), motor rpm after the gearbox, "wheel pushes
  // forward" positive. Reports with a wheel outside 1..4 or a non-finite speed are ignored.
  void update(int wheel, double motor_rpm, Clock::time_point at);

  const mecanum::Pose2d& pose() const { return odometry_.pose(); }
  // The current twist, once every wheel has reported.
  std::optional<Twist> twist() const { return twist_; }

 private:
  mecanum::MecanumKinematics kinematics_;
  mecanum::Odometry odometry_;
  std::array<std::optional<double>, 4> motor_rpm_;
  std::optional<Twist> twist_;
  std::optional<Clock::time_point> last_;
};

}  // namespace relay::lower

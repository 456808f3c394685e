#include "relay/lower/wheel_odometry.hpp"

#include <cmath>

namespace relay::lower {

WheelOdometry::WheelOdometry(mecanum::MecanumKinematics kinematics)
    : kinematics_(std::move(kinematics)) {}

void WheelOdometry::update(int wheel, double motor_rpm, Clock::time_point at) {
  if (wheel < 1 || wheel > 4 || !std::isfinite(motor_rpm)) return;
  // The motion up to now happened at the twist that held until now.
  if (twist_ && last_ && at > *last_) {
    odometry_.integrate(*twist_, std::chrono::duration<double>(at - *last_).count());
  }
  if (!last_ || at > *last_) last_ = at;
  motor_rpm_[static_cast<std::size_t>(wheel - 1)] = motor_rpm;
  mecanum::WheelSpeeds speeds;
  for (std::size_t i = 0; i < motor_rpm_.size(); ++i) {
    if (!motor_rpm_[i]) return;
    speeds.motor_rpm[i] = *motor_rpm_[i];
  }
  twist_ = kinematics_.forward(speeds);
}

}  // namespace relay::lower

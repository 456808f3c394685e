#include "relay/mecanum/odometry.hpp"

#include <cmath>
#include <numbers>

namespace relay::mecanum {
namespace {

double wrap_angle(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  if (wrapped <= -std::numbers::pi) wrapped += 2.0 * std::numbers::pi;
  return wrapped;
}

}  // namespace

bool Odometry::integrate(const Twist& body_twist, double dt_s) {
  if (!std::isfinite(body_twist.vx_mps) || !std::isfinite(body_twist.vy_mps) ||
      !std::isfinite(body_twist.wz_radps) || !std::isfinite(dt_s) || dt_s < 0.0) {
    return false;
  }
  const double dtheta = body_twist.wz_radps * dt_s;
  // Displacement in the frame of the pose at the start of the step. sin(a)/w and
  // (1 - cos a)/w lose all precision as w -> 0, so use their Taylor series there.
  double along;   // factor on the velocity itself
  double across;  // factor on the velocity rotated by +90 degrees
  if (std::abs(dtheta) < 1e-6) {
    along = dt_s * (1.0 - dtheta * dtheta / 6.0);
    across = dt_s * dtheta / 2.0;
  } else {
    along = std::sin(dtheta) / body_twist.wz_radps;
    across = (1.0 - std::cos(dtheta)) / body_twist.wz_radps;
  }
  const double dx_body = along * body_twist.vx_mps - across * body_twist.vy_mps;
  const double dy_body = across * body_twist.vx_mps + along * body_twist.vy_mps;
  const double c = std::cos(pose_.theta_rad);
  const double s = std::sin(pose_.theta_rad);
  pose_.x_m += c * dx_body - s * dy_body;
  pose_.y_m += s * dx_body + c * dy_body;
  pose_.theta_rad = wrap_angle(pose_.theta_rad + dtheta);
  return true;
}

}  // namespace relay::mecanum

#include "relay/mecanum/mecanum_kinematics.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace relay::mecanum {
namespace {

bool finite(const Twist& twist) {
  return std::isfinite(twist.vx_mps) && std::isfinite(twist.vy_mps) &&
         std::isfinite(twist.wz_radps);
}

}  // namespace

std::array<int, 4> table1_signs(MovementMode mode) {
  switch (mode) {
    case MovementMode::kForward:
      return {+1, +1, +1, +1};
    case MovementMode::kBackward:
      return {-1, -1, -1, -1};
    case MovementMode::kLeft:
      return {+1, -1, -1, +1};
    case MovementMode::kRight:
      return {-1, +1, +1, -1};
    case MovementMode::kLeftForward:
      return {+1, 0, 0, +1};
    case MovementMode::kRightBackward:
      return {-1, 0, 0, -1};
    case MovementMode::kRightForward:
      return {0, +1, +1, 0};
    case MovementMode::kLeftBackward:
      return {0, -1, -1, 0};
    case MovementMode::kClockwise:
      return {+1, -1, +1, -1};
    case MovementMode::kAnticlockwise:
      return {-1, +1, -1, +1};
    case MovementMode::kStop:
      return {0, 0, 0, 0};
  }
  return {0, 0, 0, 0};
}

std::optional<Twist> twist_for_mode(MovementMode mode, double speed_mps,
                                    const MecanumParams& params) {
  if (!std::isfinite(speed_mps) || speed_mps < 0.0) return std::nullopt;
  const double v = speed_mps;
  const double d = speed_mps / std::numbers::sqrt2;
  const double w = speed_mps / params.rotation_lever_m();
  switch (mode) {
    case MovementMode::kForward:
      return Twist{v, 0.0, 0.0};
    case MovementMode::kBackward:
      return Twist{-v, 0.0, 0.0};
    case MovementMode::kLeft:
      return Twist{0.0, v, 0.0};
    case MovementMode::kRight:
      return Twist{0.0, -v, 0.0};
    case MovementMode::kLeftForward:
      return Twist{d, d, 0.0};
    case MovementMode::kRightBackward:
      return Twist{-d, -d, 0.0};
    case MovementMode::kRightForward:
      return Twist{d, -d, 0.0};
    case MovementMode::kLeftBackward:
      return Twist{-d, d, 0.0};
    case MovementMode::kClockwise:
      return Twist{0.0, 0.0, -w};
    case MovementMode::kAnticlockwise:
      return Twist{0.0, 0.0, w};
    case MovementMode::kStop:
      return Twist{};
  }
  return std::nullopt;
}

MecanumKinematics::MecanumKinematics(const MecanumParams& params) : params_(params) {
  validate(params_);
  const double k = params_.rotation_lever_m();
  // Wheel rim speed (m/s) to motor rpm: per wheel revolution the rim travels 2 pi r.
  const double rpm_per_mps =
      params_.gear_ratio * 60.0 / (2.0 * std::numbers::pi * params_.wheel_radius_m());
  // Rows in motor order RL, RR, FL, FR (see the header for the derivation).
  InverseMatrix unit;
  unit << 1.0, 1.0, -k,  //
      1.0, -1.0, k,      //
      1.0, -1.0, -k,     //
      1.0, 1.0, k;
  inverse_ = rpm_per_mps * unit;
  forward_ = inverse_.completeOrthogonalDecomposition().pseudoInverse();
}

std::optional<InverseResult> MecanumKinematics::inverse(const Twist& twist) const {
  if (!finite(twist)) return std::nullopt;
  const Eigen::Vector3d body(twist.vx_mps, twist.vy_mps, twist.wz_radps);
  Eigen::Vector4d rpm = inverse_ * body;

  InverseResult result;
  const double peak_rpm = rpm.cwiseAbs().maxCoeff();
  if (peak_rpm > params_.max_motor_rpm) {
    result.scaled = true;
    result.scale_factor = params_.max_motor_rpm / peak_rpm;
    rpm *= result.scale_factor;
  }
  for (int i = 0; i < 4; ++i) {
    // -0.0 would print as a reversal in logs and SQL; the motor is simply stopped.
    result.speeds.motor_rpm[static_cast<std::size_t>(i)] = rpm[i] == 0.0 ? 0.0 : rpm[i];
  }
  return result;
}

std::optional<InverseResult> MecanumKinematics::motor_rpm_for_mode(MovementMode mode,
                                                                   double speed_mps) const {
  const std::optional<Twist> twist = twist_for_mode(mode, speed_mps, params_);
  if (!twist) return std::nullopt;
  std::optional<InverseResult> result = inverse(*twist);
  if (!result) return std::nullopt;
  // Force the exact zeros of Table 1: sqrt2 rounding leaves ~1e-13 rpm on the idle diagonal.
  const std::array<int, 4> signs = table1_signs(mode);
  for (std::size_t i = 0; i < 4; ++i) {
    if (signs[i] == 0) result->speeds.motor_rpm[i] = 0.0;
  }
  return result;
}

std::optional<Twist> MecanumKinematics::forward(const WheelSpeeds& speeds) const {
  Eigen::Vector4d rpm;
  for (int i = 0; i < 4; ++i) {
    const double value = speeds.motor_rpm[static_cast<std::size_t>(i)];
    if (!std::isfinite(value)) return std::nullopt;
    rpm[i] = value;
  }
  const Eigen::Vector3d body = forward_ * rpm;
  return Twist{body[0], body[1], body[2]};
}

}  // namespace relay::mecanum

#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

#include "relay/mecanum/mecanum_params.hpp"
#include "relay/command.hpp"
#include "relay/movement_mode.hpp"

namespace relay::mecanum {

// Motor numbering of the paper's Table 1, index = motor number - 1.
//
//   motor 1 = rear-left, motor 2 = rear-right, motor 3 = front-left, motor 4 = front-right;
//   a positive speed turns the motor so that its wheel pushes the platform forward.
//
// Why: the paper gives only signs. With the usual X arrangement of Mecanum wheels (the
// platform's "45 degree cross distribution": to move left, front-left and rear-right turn
// backward while front-right and rear-left turn forward) the forward-push wheel speeds are
//   FL = vx - vy - k wz,  FR = vx + vy + k wz,  RL = vx + vy - k wz,  RR = vx - vy + k wz
// with k = (wheelbase + track) / 2. "left straight" (+ - - +) says motors 1 and 4 are the
// FR/RL diagonal; "anticlockwise" (- + - +) says motors 1 and 3 are on the left side; together
// motor 1 = RL, motor 4 = FR, motor 3 = FL, motor 2 = RR. All 11 rows (the diagonals: only
// the FR/RL pair turns for left-forward, only FL/RR for right-forward) then agree with the
// table, which the tests check row by row. Any other assignment contradicts at least one row.
// Drives mounted mirrored on the right side turn the other way for the same velocity value;
// relay::canopen::DriveBusConfig::inverted_nodes handles that, the numbers here are always
// "wheel pushes forward".
enum class Motor { kRearLeft = 0, kRearRight = 1, kFrontLeft = 2, kFrontRight = 3 };

// Motor speeds after the gearbox is accounted for, i.e. what the drive's velocity loop sees.
struct WheelSpeeds {
  std::array<double, 4> motor_rpm{};  // index = motor number - 1

  double operator[](Motor motor) const { return motor_rpm[static_cast<std::size_t>(motor)]; }
};

struct InverseResult {
  WheelSpeeds speeds;
  // True when at least one motor would have exceeded max_motor_rpm and all four were scaled
  // by the same factor, so the platform still moves in the commanded direction, only slower.
  bool scaled = false;
  double scale_factor = 1.0;  // 1.0 unless scaled
};

// The body twist that realises one row of Table 1.
//   translations: speed_mps is the platform speed along the direction of travel (the
//     diagonals move at 45 degrees, so vx = vy = speed / sqrt 2 in magnitude);
//   rotations: speed_mps is the wheel rim speed, wz = speed / k, so every motor turns at the
//     same magnitude as in a straight run at the same speed;
//   stop: zero whatever the speed.
// Returns nullopt when speed_mps is negative, NaN or infinite: the mode carries the direction.
std::optional<Twist> twist_for_mode(MovementMode mode, double speed_mps,
                                    const MecanumParams& params = {});

// Table 1 itself: the sign (+1, 0, -1) of each motor for a mode, index = motor number - 1.
std::array<int, 4> table1_signs(MovementMode mode);

class MecanumKinematics {
 public:
  using InverseMatrix = Eigen::Matrix<double, 4, 3>;
  using ForwardMatrix = Eigen::Matrix<double, 3, 4>;

  // Throws std::invalid_argument when the parameters are not usable (see validate()).
  explicit MecanumKinematics(const MecanumParams& params = {});

  const MecanumParams& params() const { return params_; }
  // motor_rpm = inverse_matrix() * [vx_mps, vy_mps, wz_radps].
  const InverseMatrix& inverse_matrix() const { return inverse_; }
  // Least-squares pseudo-inverse of inverse_matrix(): [vx, vy, wz] = forward_matrix() * rpm.
  const ForwardMatrix& forward_matrix() const { return forward_; }

  // Twist to motor rpm, scaled down uniformly to the motor limit when needed. Returns nullopt
  // when any component is NaN or infinite, so a corrupt command can never reach the drives;
  // the caller rejects the command (and keeps or stops the motors as its policy says).
  std::optional<InverseResult> inverse(const Twist& twist) const;

  // The speeds of one Table 1 row; nullopt for a negative or non-finite speed.
  std::optional<InverseResult> motor_rpm_for_mode(MovementMode mode, double speed_mps) const;

  // Motor rpm (e.g. measured) to the body twist that best explains them in the least-squares
  // sense; four wheels over-determine three velocities, so slip shows up as residual, not as
  // error. Returns nullopt when any speed is NaN or infinite.
  std::optional<Twist> forward(const WheelSpeeds& speeds) const;

 private:
  MecanumParams params_;
  InverseMatrix inverse_;
  ForwardMatrix forward_;
};

}  // namespace relay::mecanum

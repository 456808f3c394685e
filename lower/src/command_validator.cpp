#include "relay/lower/command_validator.hpp"

#include <cmath>
#include <sstream>

namespace relay::lower {

namespace {

RefusedCommand rejected(std::string reason) {
  return {AckStatus::kRejected, std::move(reason)};
}

std::string number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

bool finite_or_absent(const std::optional<double>& v) {
  return !v || std::isfinite(*v);
}

}  // namespace

CommandValidator::CommandValidator(std::int32_t robot_id, CommandLimits limits,
                                   mecanum::MecanumKinematics kinematics)
    : robot_id_(robot_id), limits_(limits), kinematics_(std::move(kinematics)) {}

Verdict CommandValidator::validate(const Command& c, std::int64_t last_handled_seq,
                                   TimePoint now) const {
  if (c.robot_id != robot_id_) {
    return rejected("addressed to robot " + std::to_string(c.robot_id) + ", this is robot " +
                    std::to_string(robot_id_));
  }
  if (c.seq <= last_handled_seq) {
    return rejected("seq " + std::to_string(c.seq) + " is not after the last handled seq " +
                    std::to_string(last_handled_seq));
  }
  if (c.expires_at <= c.issued_at) return rejected("expires_at is not after issued_at");
  if (c.expires_at - c.issued_at > limits_.max_lifetime) {
    return rejected("lifetime exceeds " + std::to_string(limits_.max_lifetime.count()) + " ms");
  }
  if (c.issued_at > now + limits_.clock_skew_allowance) {
    const auto ahead = std::chrono::duration_cast<std::chrono::milliseconds>(c.issued_at - now);
    return rejected("issued " + std::to_string(ahead.count()) + " ms in the future (allowance " +
                    std::to_string(limits_.clock_skew_allowance.count()) + " ms)");
  }
  if (c.expires_at <= now) {
    const auto late = std::chrono::duration_cast<std::chrono::milliseconds>(now - c.expires_at);
    return RefusedCommand{AckStatus::kExpired,
                          "expired " + std::to_string(late.count()) + " ms before it was read"};
  }

  std::optional<mecanum::InverseResult> motion;
  if (c.kind == kCommandKindMode) {
    const std::optional<MovementMode> mode = parse_movement_mode(c.mode_text);
    if (!mode) return rejected("unknown movement mode \"" + c.mode_text + "\"");
    if (!c.speed_mps && *mode != MovementMode::kStop) {
      return rejected("mode command without speed_mps");
    }
    const double speed = c.speed_mps.value_or(0.0);
    if (!std::isfinite(speed) || speed < 0.0) {
      return rejected("speed_mps " + number(speed) + " is not a finite non-negative number");
    }
    if (speed > limits_.max_speed_mps) {
      return rejected("speed_mps " + number(speed) + " exceeds the limit " +
                      number(limits_.max_speed_mps));
    }
    motion = kinematics_.motor_rpm_for_mode(*mode, speed);
  } else if (c.kind == kCommandKindTwist) {
    const Twist& t = c.twist;
    if (!std::isfinite(t.vx_mps) || !std::isfinite(t.vy_mps) || !std::isfinite(t.wz_radps) ||
        !finite_or_absent(c.speed_mps)) {
      return rejected("twist has a value that is not a finite number");
    }
    const double planar = std::hypot(t.vx_mps, t.vy_mps);
    if (planar > limits_.max_speed_mps) {
      return rejected("planar speed " + number(planar) + " m/s exceeds the limit " +
                      number(limits_.max_speed_mps));
    }
    if (std::fabs(t.wz_radps) > limits_.max_wz_radps) {
      return rejected("wz " + number(t.wz_radps) + " rad/s exceeds the limit " +
                      number(limits_.max_wz_radps));
    }
    motion = kinematics_.inverse(t);
  } else if (c.kind == kCommandKindFaultReset) {
    AcceptedCommand reset{c, {0.0, 0.0, 0.0, 0.0}, false, 1.0, true};
    return reset;
  } else {
    return rejected("unknown command kind \"" + c.kind + "\"");
  }
  if (!motion) return rejected("kinematics produced no finite wheel speeds");
  return AcceptedCommand{c, motion->speeds.motor_rpm, motion->scaled, motion->scale_factor};
}

}  // namespace relay::lower

#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "relay/lower/signing_policy.hpp"
#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/command.hpp"

namespace relay::lower {

// What the robot accepts. Accelerations are not a property of a command: the drives ramp to
// each new target at their CiA 402 profile acceleration (0x6083/0x6084), set at bring-up.
struct CommandLimits {
  double max_speed_mps = 0.6;  // mode speed, and |(vx, vy)| of a twist
  double max_wz_radps = 1.5;   // |wz| of a twist
  // How far in the future issued_at may lie (host and database clocks disagree a little).
  std::chrono::milliseconds clock_skew_allowance{500};
  // A command valid for longer than this is refused, and no lease ever runs longer: a stale
  // lease must not drive for minutes.
  std::chrono::milliseconds max_lifetime{10000};
};

// The longest text the robot accepts in each column, in bytes (schema/006 checks the same).
// The fetch cuts each column one character past its bound, so a longer value is seen as too
// long without ever being transferred whole.
inline constexpr std::size_t kMaxKindBytes = 32;
inline constexpr std::size_t kMaxModeBytes = 32;
inline constexpr std::size_t kMaxRuleBytes = 200;
inline constexpr std::size_t kMaxKeyIdBytes = signing::kMaxKeyIdBytes;

// A command that passed every check, resolved to motor speeds.
struct AcceptedCommand {
  Command command;
  std::array<double, 4> motor_rpm{};  // motor order of the Mecanum table
  bool scaled = false;                // slowed uniformly to respect the motor limit
  double scale_factor = 1.0;
  bool fault_reset = false;  // a fault_reset command: no motion, reset the drives
};

struct RefusedCommand {
  AckStatus status = AckStatus::kRejected;  // kRejected or kExpired
  std::string reason;                       // for a person reading command_acks
};

using Verdict = std::variant<AcceptedCommand, RefusedCommand>;

// Judges one command row before anything moves. Pure: time comes in as an argument (the
// database's clock, so a wrong robot clock cannot make stale commands look fresh). Every time
// computation is checked, so no row, however extreme its times, can wrap into a valid lease.
// Order: addressing, sizes, times, contents, then the signature (the costly check last).
class CommandValidator {
 public:
  CommandValidator(std::int32_t robot_id, CommandLimits limits,
                   mecanum::MecanumKinematics kinematics, SigningPolicy signing);

  Verdict validate(const Command& command, std::int64_t last_handled_seq, TimePoint now) const;

  const CommandLimits& limits() const { return limits_; }
  const mecanum::MecanumKinematics& kinematics() const { return kinematics_; }
  const SigningPolicy& signing() const { return signing_; }

 private:
  std::optional<RefusedCommand> check_signature(const Command& c) const;

  std::int32_t robot_id_;
  CommandLimits limits_;
  mecanum::MecanumKinematics kinematics_;
  SigningPolicy signing_;
};

}  // namespace relay::lower

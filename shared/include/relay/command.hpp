#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relay/movement_mode.hpp"

namespace relay {

using Clock = std::chrono::system_clock;
using TimePoint = std::chrono::time_point<Clock, std::chrono::microseconds>;

// Body velocity in the REP-103 base frame: x forward, y left, z up, counter-clockwise positive.
struct Twist {
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double wz_radps = 0.0;
};

// One row of the `commands` table as the robot reads it. `kind` and `mode_text` stay text so
// that a row the robot does not understand can still be acked with a reason instead of lost.
struct Command {
  std::int32_t robot_id = 0;
  std::int64_t seq = 0;
  TimePoint issued_at{};
  TimePoint expires_at{};
  std::string kind;                 // "mode" or "twist"
  std::string mode_text;            // a MovementMode spelling when kind == "mode"
  std::optional<double> speed_mps;  // magnitude for mode commands
  Twist twist;                      // for twist commands
  std::string rule;                 // which host rule produced the command
  // Ed25519 signature by the host (or an operator) over every field above and the key id
  // (relay::signing::canonical_command_bytes); empty key_id and signature: unsigned.
  std::string key_id;
  std::vector<std::uint8_t> signature;
};

// The command as the database will hold it: the twist columns are NULL unless kind is twist, and
// the robot reads NULL as NaN. Host and operators sign and store this form, so the robot verifies
// exactly what it reads.
Command as_stored(Command command);

inline constexpr std::string_view kCommandKindMode = "mode";
inline constexpr std::string_view kCommandKindTwist = "twist";
// Clears latched drive faults (CiA 402 fault reset) and re-enables the drives; the wheels stay
// stopped until the next motion command.
inline constexpr std::string_view kCommandKindFaultReset = "fault_reset";

// Outcome recorded in `command_acks.status`.
enum class AckStatus { kExecuted, kRejected, kSuperseded, kExpired };
std::string_view to_string(AckStatus status);
std::optional<AckStatus> parse_ack_status(std::string_view text);

}  // namespace relay

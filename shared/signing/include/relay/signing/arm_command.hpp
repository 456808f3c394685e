#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relay/command.hpp"

namespace relay::signing {

// The gripper states `arm_commands.gripper` holds (schema/016_arm_commands.sql).
inline constexpr std::string_view kGripperOpen = "open";
inline constexpr std::string_view kGripperClosed = "closed";

// One row of `arm_commands` as the arm reads it: be at the joint targets, gripper in the given
// state, at at_pick_time, within the lease [issued_at, expires_at]. `gripper` stays text, like
// Command::kind, so that a row the arm does not understand can still be acked with a reason.
struct ArmCommand {
  std::int32_t arm_id = 0;
  std::int64_t seq = 0;
  TimePoint issued_at{};
  TimePoint expires_at{};
  double base_deg = 0.0;
  double shoulder_deg = 0.0;
  double elbow_deg = 0.0;
  std::string gripper;  // kGripperOpen or kGripperClosed
  TimePoint at_pick_time{};
  std::optional<std::int64_t> part_id;  // NULL in the table: no part
  std::string rule;                     // why the host issued it
  // Ed25519 signature by the host over every field above and the key id
  // (canonical_arm_command_bytes); empty key_id and signature: unsigned.
  std::string key_id;
  std::vector<std::uint8_t> signature;
};

}  // namespace relay::signing

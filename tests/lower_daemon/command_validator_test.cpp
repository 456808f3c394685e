#include "relay/lower/command_validator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace relay::lower {
namespace {

const TimePoint kNow = TimePoint(std::chrono::seconds(1'800'000'000));

Command mode_command(std::int64_t seq, const std::string& mode, std::optional<double> speed) {
  Command c;
  c.robot_id = 7;
  c.seq = seq;
  c.issued_at = kNow - std::chrono::milliseconds(20);
  c.expires_at = kNow + std::chrono::milliseconds(500);
  c.kind = "mode";
  c.mode_text = mode;
  c.speed_mps = speed;
  return c;
}

Command twist_command(std::int64_t seq, Twist t) {
  Command c = mode_command(seq, "", std::nullopt);
  c.kind = "twist";
  c.twist = t;
  return c;
}

CommandValidator validator(CommandLimits limits = {}) {
  return CommandValidator(7, limits, mecanum::MecanumKinematics{});
}

// Every class of bad row, with the status and a piece of the reason a person should read.
struct BadRow {
  const char* name;
  Command command;
  AckStatus status;
  const char* reason;
};

TEST(CommandValidator, RefusesEveryClassOfBadRowWithAReason) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<BadRow> rows;
  {
    Command c = mode_command(5, "forward", 0.2);
    c.robot_id = 8;
    rows.push_back({"other robot", c, AckStatus::kRejected, "robot 8"});
  }
  rows.push_back(
      {"old seq", mode_command(3, "forward", 0.2), AckStatus::kRejected, "last handled"});
  rows.push_back(
      {"same seq", mode_command(4, "forward", 0.2), AckStatus::kRejected, "last handled"});
  {
    Command c = mode_command(5, "forward", 0.2);
    c.expires_at = kNow - std::chrono::milliseconds(1);
    rows.push_back({"expired", c, AckStatus::kExpired, "expired"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.issued_at = kNow + std::chrono::seconds(2);
    c.expires_at = kNow + std::chrono::seconds(3);
    rows.push_back({"future", c, AckStatus::kRejected, "future"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.expires_at = c.issued_at;
    rows.push_back({"no lifetime", c, AckStatus::kRejected, "not after issued_at"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.expires_at = kNow + std::chrono::hours(1);
    rows.push_back({"lease too long", c, AckStatus::kRejected, "lifetime"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.kind = "teleport";
    rows.push_back({"unknown kind", c, AckStatus::kRejected, "unknown command kind"});
  }
  rows.push_back(
      {"unknown mode", mode_command(5, "moonwalk", 0.2), AckStatus::kRejected, "moonwalk"});
  rows.push_back({"no speed", mode_command(5, "forward", std::nullopt), AckStatus::kRejected,
                  "without speed"});
  rows.push_back(
      {"negative speed", mode_command(5, "forward", -0.1), AckStatus::kRejected, "non-negative"});
  rows.push_back({"NaN speed", mode_command(5, "left", nan), AckStatus::kRejected, "finite"});
  rows.push_back({"infinite speed", mode_command(5, "left", inf), AckStatus::kRejected, "finite"});
  rows.push_back({"too fast", mode_command(5, "forward", 0.61), AckStatus::kRejected, "exceeds"});
  rows.push_back({"NaN twist", twist_command(5, {0.1, nan, 0}), AckStatus::kRejected, "finite"});
  rows.push_back(
      {"twist too fast", twist_command(5, {0.5, 0.5, 0}), AckStatus::kRejected, "planar speed"});
  rows.push_back({"spin too fast", twist_command(5, {0, 0, 1.6}), AckStatus::kRejected, "wz"});

  const CommandValidator v = validator();
  for (const BadRow& row : rows) {
    const Verdict verdict = v.validate(row.command, 4, kNow);
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(verdict)) << row.name;
    const auto& refused = std::get<RefusedCommand>(verdict);
    EXPECT_EQ(refused.status, row.status) << row.name;
    EXPECT_NE(refused.reason.find(row.reason), std::string::npos)
        << row.name << ": " << refused.reason;
  }
}

TEST(CommandValidator, AcceptsTable1ModesWithTheirSignPattern) {
  const CommandValidator v = validator();
  for (MovementMode mode : kAllMovementModes) {
    const Verdict verdict = v.validate(mode_command(5, std::string(to_string(mode)), 0.2), 4, kNow);
    ASSERT_TRUE(std::holds_alternative<AcceptedCommand>(verdict)) << to_string(mode);
    const auto& accepted = std::get<AcceptedCommand>(verdict);
    const std::array<int, 4> signs = mecanum::table1_signs(mode);
    for (int m = 0; m < 4; ++m) {
      const double rpm = accepted.motor_rpm[m];
      const int sign = rpm > 1e-9 ? 1 : (rpm < -1e-9 ? -1 : 0);
      EXPECT_EQ(sign, signs[m]) << to_string(mode) << " motor " << m + 1;
    }
  }
}

TEST(CommandValidator, StopNeedsNoSpeedAndSkewWithinAllowanceIsAccepted) {
  const CommandValidator v = validator();
  EXPECT_TRUE(std::holds_alternative<AcceptedCommand>(
      v.validate(mode_command(5, "stop", std::nullopt), 4, kNow)));
  Command c = mode_command(5, "forward", 0.2);
  c.issued_at = kNow + std::chrono::milliseconds(400);
  c.expires_at = kNow + std::chrono::milliseconds(900);
  EXPECT_TRUE(std::holds_alternative<AcceptedCommand>(v.validate(c, 4, kNow)));
}

TEST(CommandValidator, FastTwistIsScaledToTheMotorLimitKeepingDirection) {
  CommandLimits generous;
  generous.max_speed_mps = 3.0;
  const CommandValidator v = validator(generous);
  const Verdict verdict = v.validate(twist_command(5, {2.0, 1.0, 0.0}), 4, kNow);
  ASSERT_TRUE(std::holds_alternative<AcceptedCommand>(verdict));
  const auto& a = std::get<AcceptedCommand>(verdict);
  EXPECT_TRUE(a.scaled);
  EXPECT_LT(a.scale_factor, 1.0);
  double peak = 0;
  for (double rpm : a.motor_rpm) peak = std::max(peak, std::fabs(rpm));
  EXPECT_NEAR(peak, 2000.0, 1e-6);
  const auto twist = mecanum::MecanumKinematics{}.forward({a.motor_rpm});
  ASSERT_TRUE(twist.has_value());
  EXPECT_NEAR(twist->vy_mps / twist->vx_mps, 0.5, 1e-9);  // same direction, slower
}

}  // namespace
}  // namespace relay::lower

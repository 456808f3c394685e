#include "relay/lower/command_validator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "relay/signing/key_files.hpp"
#include "test_times.hpp"

namespace relay::lower {
namespace {

using test::at_us;
using test::kNow;

constexpr std::int64_t kInt64Min = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();
// extract(epoch FROM ...) * 1e6 of the overflow row of issue 10, as the fetch sends them.
constexpr std::int64_t k4713BcUs = -210863520000000000;
constexpr std::int64_t k294000AdUs = 9215576668800000000;

Command mode_command(std::int64_t seq, const std::string& mode, std::optional<double> speed) {
  Command c;
  c.robot_id = 7;
  c.seq = seq;
  c.issued_at = kNow - std::chrono::milliseconds(20);
  c.expires_at = kNow + std::chrono::milliseconds(500);
  c.kind = "mode";
  c.mode_text = mode;
  c.speed_mps = speed;
  return as_stored(c);  // as the robot reads it: NULL twist columns are NaN
}

Command twist_command(std::int64_t seq, Twist t) {
  Command c = mode_command(seq, "", std::nullopt);
  c.kind = "twist";
  c.twist = t;
  return c;
}

SigningPolicy unsigned_policy() {
  SigningPolicy p;
  p.require_signatures = false;
  return p;
}

CommandValidator validator(CommandLimits limits = {}, SigningPolicy signing = unsigned_policy()) {
  return CommandValidator(7, limits, mecanum::MecanumKinematics{}, std::move(signing));
}

const RefusedCommand& refused(const Verdict& v) {
  static const RefusedCommand none{AckStatus::kExecuted, "(accepted)"};
  return std::holds_alternative<RefusedCommand>(v) ? std::get<RefusedCommand>(v) : none;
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
  {
    Command c = mode_command(5, "forward", 0.2);
    c.twist.vx_mps = 0.5;  // the host leaves the twist NULL on a mode row
    rows.push_back({"twist on a mode row", c, AckStatus::kRejected, "twist columns are set"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.kind = "fault_reset";
    c.twist = {0.0, 0.0, 0.0};
    rows.push_back({"twist on a fault_reset", c, AckStatus::kRejected, "twist columns are set"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.kind = std::string(33, 'm');
    rows.push_back({"kind too long", c, AckStatus::kRejected, "kind is longer than 32 bytes"});
  }
  {
    Command c = mode_command(5, std::string(33, 'f'), 0.2);
    rows.push_back({"mode too long", c, AckStatus::kRejected, "mode is longer than 32 bytes"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.rule = std::string(201, 'r');
    rows.push_back({"rule too long", c, AckStatus::kRejected, "rule is longer than 200 bytes"});
  }
  {
    Command c = mode_command(5, "forward", 0.2);
    c.key_id = std::string(65, 'k');
    rows.push_back({"key id too long", c, AckStatus::kRejected, "key_id is longer than 64"});
  }

  const CommandValidator v = validator();
  for (const BadRow& row : rows) {
    const Verdict verdict = v.validate(row.command, 4, kNow);
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(verdict)) << row.name;
    EXPECT_EQ(refused(verdict).status, row.status) << row.name;
    EXPECT_NE(refused(verdict).reason.find(row.reason), std::string::npos)
        << row.name << ": " << refused(verdict).reason;
  }
}

// Issue 10, defect 1: '4713-01-01 BC' to '294000-01-01' has a lifetime beyond int64
// microseconds, which unchecked arithmetic wrapped into a negative one that passed the check.
TEST(CommandValidator, TimesAtTheEdgesOfTimestamptzAndInt64AreRejectedNeverWrapped) {
  const CommandValidator v = validator();
  struct Case {
    const char* name;
    std::int64_t issued_us;
    std::int64_t expires_us;
    const char* reason;
  };
  const std::int64_t now_us = kNow.time_since_epoch().count();
  const std::vector<Case> cases{
      {"4713 BC .. 294000 AD", k4713BcUs, k294000AdUs, "not representable"},
      {"INT64_MIN .. INT64_MAX", kInt64Min, kInt64Max, "not representable"},
      {"INT64_MIN .. now + 1 s", kInt64Min, now_us + 1'000'000, "not representable"},
      {"now .. INT64_MAX", now_us - 1000, kInt64Max, "exceeds the limit"},
      {"4713 BC .. now + 1 s", k4713BcUs, now_us + 1'000'000, "exceeds the limit"},
      {"INT64_MAX - 1 s .. INT64_MAX", kInt64Max - 1'000'000, kInt64Max, "in the future"},
      {"INT64_MIN .. INT64_MIN + 1 s", kInt64Min, kInt64Min + 1'000'000, "not representable"},
      {"294000 AD, 1 s", k294000AdUs, k294000AdUs + 1'000'000, "in the future"},
      {"4713 BC, 1 s", k4713BcUs, k4713BcUs + 1'000'000, "expired"},
  };
  for (const Case& c : cases) {
    Command cmd = mode_command(5, "forward", 0.2);
    cmd.issued_at = at_us(c.issued_us);
    cmd.expires_at = at_us(c.expires_us);
    const Verdict verdict = v.validate(cmd, 4, kNow);
    ASSERT_TRUE(std::holds_alternative<RefusedCommand>(verdict)) << c.name;
    EXPECT_NE(refused(verdict).reason.find(c.reason), std::string::npos)
        << c.name << ": " << refused(verdict).reason;
  }
  // The database clock itself at the edges: still no wrap.
  Command cmd = mode_command(5, "forward", 0.2);
  EXPECT_TRUE(std::holds_alternative<RefusedCommand>(v.validate(cmd, 4, at_us(kInt64Min))));
  EXPECT_TRUE(std::holds_alternative<RefusedCommand>(v.validate(cmd, 4, at_us(kInt64Max))));
}

// Found by fuzz_command_validator (regressions/command_validator/): a fault_reset row with
// speed_mps NaN, and a twist row with speed_mps far beyond the limit, were accepted.
TEST(CommandValidator, SpeedColumnsOfFaultResetAndTwistRowsAreChecked) {
  const CommandValidator v = validator();
  for (const double speed :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 0.2}) {
    Command c = mode_command(5, "", speed);
    c.kind = "fault_reset";
    EXPECT_EQ(refused(v.validate(c, 4, kNow)).reason, "speed_mps is set on a fault_reset command");
  }
  Command reset = mode_command(5, "", std::nullopt);
  reset.kind = "fault_reset";
  EXPECT_TRUE(std::holds_alternative<AcceptedCommand>(v.validate(reset, 4, kNow)));

  Command twist = twist_command(5, {0.1, 0.0, 0.0});
  twist.speed_mps = 1e300;
  EXPECT_EQ(refused(v.validate(twist, 4, kNow)).reason,
            "speed_mps 1e+300 of a twist is outside 0..0.6");
  twist.speed_mps = -0.1;
  EXPECT_NE(refused(v.validate(twist, 4, kNow)).reason.find("outside 0..0.6"), std::string::npos);
  twist.speed_mps = 0.1;
  EXPECT_TRUE(std::holds_alternative<AcceptedCommand>(v.validate(twist, 4, kNow)));
  twist.speed_mps.reset();
  EXPECT_TRUE(std::holds_alternative<AcceptedCommand>(v.validate(twist, 4, kNow)));
}

TEST(CommandValidator, ReasonsPrintEveryDigitANumberNeeds) {
  const CommandValidator v = validator();
  EXPECT_EQ(refused(v.validate(mode_command(5, "forward", 0.6000001), 4, kNow)).reason,
            "speed_mps 0.6000001 exceeds the limit 0.6");
  EXPECT_EQ(refused(v.validate(mode_command(5, "forward", 0.6000000000000001), 4, kNow)).reason,
            "speed_mps 0.6000000000000001 exceeds the limit 0.6");
  Command late = mode_command(5, "forward", 0.2);
  late.issued_at = kNow + std::chrono::microseconds(500'001);
  late.expires_at = late.issued_at + std::chrono::seconds(1);
  EXPECT_EQ(refused(v.validate(late, 4, kNow)).reason,
            "issued 500.001 ms in the future (allowance 500 ms)");
  Command long_lease = mode_command(5, "forward", 0.2);
  long_lease.expires_at = long_lease.issued_at + std::chrono::microseconds(10'000'001);
  EXPECT_EQ(refused(v.validate(long_lease, 4, kNow)).reason,
            "lifetime 10000.001 ms exceeds the limit 10000 ms");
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

// Signed commands (issue 10, item 10): the robot obeys only keys it lists.
class SignedCommands : public ::testing::Test {
 protected:
  SignedCommands()
      : host_a_(signing::generate_key_pair("host-a")),
        host_b_(signing::generate_key_pair("host-b")),
        stranger_(signing::generate_key_pair("host-a")) {}  // same id, another key

  SigningPolicy trusting(std::initializer_list<const signing::KeyPair*> keys) {
    SigningPolicy p;
    for (const signing::KeyPair* k : keys) p.verifier.add_key(k->key_id, k->public_key);
    return p;
  }
  static Command signed_by(const signing::KeyPair& key, Command c) {
    signing::CommandSigner(key.key_id, key.secret_key).sign_in_place(c);
    return c;
  }
  static std::string verdict_text(const Verdict& v) {
    return std::holds_alternative<AcceptedCommand>(v) ? "accepted" : refused(v).reason;
  }

  signing::KeyPair host_a_;
  signing::KeyPair host_b_;
  signing::KeyPair stranger_;
};

TEST_F(SignedCommands, OnlyRowsSignedByAListedKeyOverExactlyTheirFieldsRun) {
  const CommandValidator v = validator({}, trusting({&host_a_}));
  const Command good = signed_by(host_a_, mode_command(5, "forward", 0.2));
  EXPECT_EQ(verdict_text(v.validate(good, 4, kNow)), "accepted");

  EXPECT_EQ(verdict_text(v.validate(mode_command(5, "forward", 0.2), 4, kNow)), "unsigned command");
  const Command forged = signed_by(stranger_, mode_command(5, "forward", 0.2));
  EXPECT_NE(verdict_text(v.validate(forged, 4, kNow)).find("bad signature (does not verify"),
            std::string::npos);
  const Command unknown = signed_by(host_b_, mode_command(5, "forward", 0.2));
  EXPECT_EQ(verdict_text(v.validate(unknown, 4, kNow)),
            "bad signature (unknown key id \"host-b\")");
  Command truncated = good;
  truncated.signature.pop_back();
  EXPECT_NE(verdict_text(v.validate(truncated, 4, kNow)).find("bad signature (malformed"),
            std::string::npos);
  Command key_only = good;
  key_only.signature.clear();
  EXPECT_NE(verdict_text(v.validate(key_only, 4, kNow)).find("bad signature (malformed"),
            std::string::npos);

  // Every field is covered: a change anywhere, however small, breaks the signature.
  std::vector<std::pair<const char*, Command>> changed;
  auto with = [&](const char* name, auto&& change) {
    Command c = good;
    change(c);
    changed.emplace_back(name, c);
  };
  with("speed", [](Command& c) { c.speed_mps = 0.2000001; });
  with("mode", [](Command& c) { c.mode_text = "backward"; });
  with("expires_at", [](Command& c) { c.expires_at += std::chrono::microseconds(1); });
  with("issued_at", [](Command& c) { c.issued_at -= std::chrono::microseconds(1); });
  with("rule", [](Command& c) { c.rule = "tampered"; });
  with("key id", [](Command& c) { c.key_id = "host-b"; });
  for (const auto& [name, c] : changed) {
    EXPECT_NE(verdict_text(v.validate(c, 4, kNow)).find("bad signature"), std::string::npos)
        << name;
  }
  // Copied to another seq of this robot, or to another robot (whose validator lists the key).
  Command other_seq = good;
  other_seq.seq = 6;
  EXPECT_NE(verdict_text(v.validate(other_seq, 4, kNow)).find("bad signature"), std::string::npos);
  Command other_robot = good;
  other_robot.robot_id = 8;
  const CommandValidator robot8(8, {}, mecanum::MecanumKinematics{}, trusting({&host_a_}));
  EXPECT_NE(verdict_text(robot8.validate(other_robot, 4, kNow)).find("bad signature"),
            std::string::npos);
}

TEST_F(SignedCommands, RotationListsTheNewKeyBesideTheOldOne) {
  const Command old_key = signed_by(host_a_, mode_command(5, "left", 0.2));
  const Command new_key = signed_by(host_b_, mode_command(5, "left", 0.2));
  const CommandValidator both = validator({}, trusting({&host_a_, &host_b_}));
  EXPECT_EQ(verdict_text(both.validate(old_key, 4, kNow)), "accepted");
  EXPECT_EQ(verdict_text(both.validate(new_key, 4, kNow)), "accepted");
  // The old key removed: its rows no longer run.
  const CommandValidator only_new = validator({}, trusting({&host_b_}));
  EXPECT_EQ(verdict_text(only_new.validate(new_key, 4, kNow)), "accepted");
  EXPECT_EQ(verdict_text(only_new.validate(old_key, 4, kNow)),
            "bad signature (unknown key id \"host-a\")");
}

TEST_F(SignedCommands, UnsignedRowsRunOnlyWhenAllowedAndBadSignaturesNever) {
  SigningPolicy lax = trusting({&host_a_});
  lax.require_signatures = false;
  const CommandValidator v = validator({}, lax);
  EXPECT_EQ(verdict_text(v.validate(mode_command(5, "forward", 0.2), 4, kNow)), "accepted");
  const Command forged = signed_by(stranger_, mode_command(5, "forward", 0.2));
  EXPECT_NE(verdict_text(v.validate(forged, 4, kNow)).find("bad signature"), std::string::npos);

  SigningPolicy stops = trusting({&host_a_});
  stops.allow_unsigned_stop = true;
  const CommandValidator s = validator({}, stops);
  EXPECT_EQ(verdict_text(s.validate(mode_command(5, "stop", 0.0), 4, kNow)), "accepted");
  EXPECT_EQ(verdict_text(s.validate(mode_command(5, "forward", 0.2), 4, kNow)), "unsigned command");
  Command reset = mode_command(5, "", std::nullopt);
  reset.kind = "fault_reset";
  EXPECT_EQ(verdict_text(s.validate(reset, 4, kNow)), "unsigned command");
  // Without allow_unsigned_stop even a stop must be signed.
  const CommandValidator strict = validator({}, trusting({&host_a_}));
  EXPECT_EQ(verdict_text(strict.validate(mode_command(5, "stop", 0.0), 4, kNow)),
            "unsigned command");
  EXPECT_EQ(
      verdict_text(strict.validate(signed_by(host_a_, mode_command(5, "stop", 0.0)), 4, kNow)),
      "accepted");
}

}  // namespace
}  // namespace relay::lower

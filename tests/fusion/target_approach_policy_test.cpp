#include "relay/fusion/target_approach_policy.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace relay::fusion {
namespace {

using relay::MovementMode;
using relay::decision::Decision;
using relay::perception::RangeSource;
using relay::perception::TargetObservation;
using namespace std::chrono_literals;

const std::chrono::system_clock::time_point kNow{std::chrono::seconds(1'800'000'000)};

Decision obstacle(MovementMode mode, const std::string& rule) {
  Decision d;
  d.mode = mode;
  d.speed_mps = mode == MovementMode::kStop ? 0.0 : 0.2;
  d.explanation.rule = rule;
  d.explanation.valid_beams = 1081;
  return d;
}

TargetObservation seen(double bearing_deg, std::optional<double> range_mm,
                       std::chrono::milliseconds age = 40ms) {
  TargetObservation t;
  t.frame_seq = 7;
  t.time = kNow - age;
  t.recognized = true;
  t.bearing_rad = bearing_deg * std::numbers::pi / 180.0;
  t.range_mm = range_mm;
  t.range_source = range_mm ? RangeSource::kDepth : RangeSource::kNone;
  t.inliers = 42;
  t.confidence = 0.6;
  return t;
}

struct Case {
  const char* name;
  Decision obstacle;
  std::optional<TargetObservation> target;
  MovementMode mode;
  std::string rule;
  bool target_used;
};

// Names instead of byte dumps in test listings.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

class ApproachTable : public ::testing::TestWithParam<Case> {};

TEST_P(ApproachTable, DecidesModeAndRule) {
  const Case& c = GetParam();
  const TargetApproachPolicy policy;  // deadband 5 deg, stop 600 mm, max age 500 ms
  const ApproachDecision out = policy.decide(c.obstacle, c.target, kNow);
  EXPECT_EQ(out.decision.mode, c.mode) << to_string(out.decision.mode) << " " << out.text;
  EXPECT_EQ(out.rule(), c.rule) << out.text;
  EXPECT_EQ(out.target_used, c.target_used);
  EXPECT_EQ(out.obstacle_rule, c.obstacle.explanation.rule);
  EXPECT_EQ(out.text.rfind(c.rule, 0), 0u) << "text starts with the rule id: " << out.text;
  EXPECT_FALSE(out.twist.has_value()) << "mode output by default";
  if (out.decision.mode == MovementMode::kStop) {
    EXPECT_EQ(out.decision.speed_mps, 0.0);
  }
}

const Decision kClear = obstacle(MovementMode::kForward, "paper.d2_far");
const Decision kBeside = obstacle(MovementMode::kForward, "paper.d1_clear");

INSTANTIATE_TEST_SUITE_P(
    TargetApproachPolicy, ApproachTable,
    ::testing::Values(
        // The obstacle rule overrides whenever it asks for anything but forward.
        Case{"back_overrides_target", obstacle(MovementMode::kBackward, "paper.d2_back"),
             seen(0.0, 2000.0), MovementMode::kBackward, "obstacle.paper.d2_back", false},
        Case{"anticlockwise_overrides_turn_right",
             obstacle(MovementMode::kAnticlockwise, "paper.theta_anticlockwise"),
             seen(-20.0, 2000.0), MovementMode::kAnticlockwise,
             "obstacle.paper.theta_anticlockwise", false},
        Case{"clockwise_overrides_stop_at_target",
             obstacle(MovementMode::kClockwise, "paper.theta_clockwise"), seen(0.0, 300.0),
             MovementMode::kClockwise, "obstacle.paper.theta_clockwise", false},
        Case{"blind_laser_stops", obstacle(MovementMode::kStop, "no_valid_beam"), seen(0.0, 2000.0),
             MovementMode::kStop, "obstacle.no_valid_beam", false},
        Case{"override_without_target", obstacle(MovementMode::kBackward, "corridor.back"),
             std::nullopt, MovementMode::kBackward, "obstacle.corridor.back", false},
        // No usable target: the obstacle rule's forward.
        Case{"no_observation", kClear, std::nullopt, MovementMode::kForward, "fusion.no_target",
             false},
        Case{"not_recognized", kClear, TargetObservation{}, MovementMode::kForward,
             "fusion.no_target", false},
        Case{"stale_just_over", kClear, seen(20.0, 2000.0, 501ms), MovementMode::kForward,
             "fusion.stale_target", false},
        Case{"stale_future", kClear, seen(20.0, 2000.0, -501ms), MovementMode::kForward,
             "fusion.stale_target", false},
        Case{"fresh_at_max_age", kClear, seen(20.0, 2000.0, 500ms), MovementMode::kAnticlockwise,
             "fusion.turn_to_target", true},
        // Turning: strictly beyond the deadband, toward the side of the target.
        Case{"left_turns_anticlockwise", kClear, seen(12.3, 1840.0), MovementMode::kAnticlockwise,
             "fusion.turn_to_target", true},
        Case{"right_turns_clockwise", kBeside, seen(-12.3, 1840.0), MovementMode::kClockwise,
             "fusion.turn_to_target", true},
        Case{"exactly_deadband_left_goes_forward", kClear, seen(5.0, 1840.0),
             MovementMode::kForward, "fusion.approach_target", true},
        Case{"exactly_deadband_right_goes_forward", kClear, seen(-5.0, 1840.0),
             MovementMode::kForward, "fusion.approach_target", true},
        Case{"just_beyond_deadband_turns", kClear, seen(5.01, 1840.0), MovementMode::kAnticlockwise,
             "fusion.turn_to_target", true},
        Case{"centred_approaches", kClear, seen(0.0, 1840.0), MovementMode::kForward,
             "fusion.approach_target", true},
        Case{"no_range_still_approaches", kClear, seen(1.0, std::nullopt), MovementMode::kForward,
             "fusion.approach_target", true},
        // Stopping: at or inside the stop distance, whatever the bearing.
        Case{"exactly_stop_distance_stops", kClear, seen(0.0, 600.0), MovementMode::kStop,
             "fusion.stop_at_target", true},
        Case{"just_outside_stop_distance_approaches", kClear, seen(0.0, 600.5),
             MovementMode::kForward, "fusion.approach_target", true},
        Case{"inside_stop_distance_off_axis_stops", kClear, seen(30.0, 450.0), MovementMode::kStop,
             "fusion.stop_at_target", true}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

TEST(TargetApproachPolicy, ExplanationCarriesTheNumbers) {
  const TargetApproachPolicy policy;
  const ApproachDecision out = policy.decide(kClear, seen(12.3, 1840.0), kNow);
  EXPECT_EQ(out.text.rfind("fusion.turn_to_target bearing=12.3deg range=1840mm", 0), 0u)
      << out.text;
  EXPECT_NE(out.text.find("obstacle=paper.d2_far"), std::string::npos) << out.text;
  ASSERT_TRUE(out.target_age_ms.has_value());
  EXPECT_DOUBLE_EQ(*out.target_age_ms, 40.0);

  const ApproachDecision none = policy.decide(kClear, std::nullopt, kNow);
  EXPECT_NE(none.text.find("-> obstacle=paper.d2_far"), std::string::npos) << none.text;
  EXPECT_EQ(none.decision.speed_mps, kClear.speed_mps);

  const ApproachDecision back =
      policy.decide(obstacle(MovementMode::kBackward, "paper.d2_back"), seen(0.0, 2000.0), kNow);
  EXPECT_NE(back.text.find("overrides target"), std::string::npos) << back.text;
}

TEST(TargetApproachPolicy, KeepsTheObstacleDetailsOfTheDecision) {
  Decision back = obstacle(MovementMode::kBackward, "paper.d2_back");
  back.explanation.obstacle = relay::decision::locate({}, 540, 400.0, 0.0);
  const ApproachDecision out = TargetApproachPolicy{}.decide(back, seen(0.0, 2000.0), kNow);
  ASSERT_TRUE(out.decision.explanation.obstacle.has_value());
  EXPECT_EQ(out.decision.explanation.obstacle->beam_index, 540u);
  EXPECT_EQ(out.decision.explanation.valid_beams, 1081u);
  EXPECT_EQ(out.decision.speed_mps, back.speed_mps);
}

TEST(TargetApproachPolicy, ConfiguredDeadbandStopDistanceAndAge) {
  ApproachConfig config;
  config.deadband_deg = 10.0;
  config.stop_distance_mm = 1000.0;
  config.max_observation_age = 100ms;
  const TargetApproachPolicy policy(config);
  EXPECT_EQ(policy.decide(kClear, seen(9.0, 2000.0), kNow).rule(), kRuleApproachTarget);
  EXPECT_EQ(policy.decide(kClear, seen(11.0, 2000.0), kNow).rule(), kRuleTurnToTarget);
  EXPECT_EQ(policy.decide(kClear, seen(0.0, 1000.0), kNow).rule(), kRuleStopAtTarget);
  EXPECT_EQ(policy.decide(kClear, seen(0.0, 2000.0, 101ms), kNow).rule(), kRuleStaleTarget);
}

struct TwistCase {
  const char* name;
  double bearing_deg;
  std::optional<double> range_mm;
  MovementMode mode;
  double vx_mps;
  double wz_radps;
};

void PrintTo(const TwistCase& c, std::ostream* os) {
  *os << c.name;
}

class ApproachTwistTable : public ::testing::TestWithParam<TwistCase> {};

TEST_P(ApproachTwistTable, ProportionalTwist) {
  const TwistCase& c = GetParam();
  ApproachConfig config;
  config.twist_output = true;  // max vx 0.2, max wz 0.6, 1.5 rad/s per rad, in place > 20 deg
  const TargetApproachPolicy policy(config);
  const ApproachDecision out = policy.decide(kClear, seen(c.bearing_deg, c.range_mm), kNow);
  ASSERT_TRUE(out.twist.has_value()) << out.text;
  EXPECT_EQ(out.decision.mode, c.mode) << out.text;
  EXPECT_NEAR(out.twist->vx_mps, c.vx_mps, 1e-9) << out.text;
  EXPECT_NEAR(out.twist->wz_radps, c.wz_radps, 1e-9) << out.text;
  EXPECT_EQ(out.twist->vy_mps, 0.0);
  EXPECT_NE(out.text.find("twist vx="), std::string::npos);
}

constexpr double kRad = std::numbers::pi / 180.0;

INSTANTIATE_TEST_SUITE_P(
    TargetApproachPolicy, ApproachTwistTable,
    ::testing::Values(
        TwistCase{"far_centred_full_speed", 0.0, 3000.0, MovementMode::kForward, 0.2, 0.0},
        TwistCase{"inside_deadband_no_turn", 4.0, 3000.0, MovementMode::kForward, 0.2, 0.0},
        TwistCase{"left_turns_while_driving", 10.0, 3000.0, MovementMode::kAnticlockwise, 0.2,
                  1.5 * 10.0 * kRad},
        TwistCase{"right_turns_while_driving", -10.0, 3000.0, MovementMode::kClockwise, 0.2,
                  -1.5 * 10.0 * kRad},
        TwistCase{"wide_bearing_turns_in_place_clamped", 40.0, 3000.0, MovementMode::kAnticlockwise,
                  0.0, 0.6},
        TwistCase{"slows_down_near_stop", 0.0, 900.0, MovementMode::kForward, 0.1, 0.0},
        TwistCase{"no_range_full_speed", 0.0, std::nullopt, MovementMode::kForward, 0.2, 0.0},
        TwistCase{"arrived_zero_twist", 15.0, 600.0, MovementMode::kStop, 0.0, 0.0}),
    [](const ::testing::TestParamInfo<TwistCase>& info) { return std::string(info.param.name); });

TEST(TargetApproachPolicy, TwistOnlyWhenTheTargetDecides) {
  ApproachConfig config;
  config.twist_output = true;
  const TargetApproachPolicy policy(config);
  EXPECT_FALSE(policy.decide(kClear, std::nullopt, kNow).twist.has_value());
  EXPECT_FALSE(
      policy.decide(obstacle(MovementMode::kBackward, "paper.d2_back"), seen(0.0, 2000.0), kNow)
          .twist.has_value());
}

TEST(TargetApproachPolicy, RejectsBadConfiguration) {
  const auto make = [](auto edit) {
    ApproachConfig c;
    edit(c);
    return TargetApproachPolicy(c);
  };
  EXPECT_THROW(make([](ApproachConfig& c) { c.deadband_deg = -1.0; }), std::invalid_argument);
  EXPECT_THROW(make([](ApproachConfig& c) { c.stop_distance_mm = -1.0; }), std::invalid_argument);
  EXPECT_THROW(make([](ApproachConfig& c) { c.stop_distance_mm = std::nan(""); }),
               std::invalid_argument);
  EXPECT_THROW(make([](ApproachConfig& c) { c.max_observation_age = -1ms; }),
               std::invalid_argument);
  EXPECT_THROW(make([](ApproachConfig& c) { c.max_vx_mps = -0.1; }), std::invalid_argument);
  EXPECT_THROW(make([](ApproachConfig& c) { c.wz_per_bearing_rad = INFINITY; }),
               std::invalid_argument);
  EXPECT_NO_THROW(make([](ApproachConfig& c) { c.deadband_deg = 0.0; }));
}

}  // namespace
}  // namespace relay::fusion

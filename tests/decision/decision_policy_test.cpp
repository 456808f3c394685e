#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "relay/decision/corridor_policy.hpp"
#include "relay/decision/obstacle_avoidance.hpp"

namespace relay::decision {
namespace {

using relay::MovementMode;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::uint32_t kNoReturn = 1;  // a SCIP error code

// UST-10LX layout: 1081 beams, -135..+135 degrees in 0.25 degree steps, all "no return" except
// the beams given.
struct UstScan {
  std::vector<std::uint32_t> ranges = std::vector<std::uint32_t>(1081, kNoReturn);
  RangeScan view() const {
    RangeScan scan;
    scan.angle_min_rad = -135.0 * kDeg;
    scan.angle_increment_rad = 0.25 * kDeg;
    scan.ranges_mm = ranges;
    return scan;
  }
  UstScan& set(double angle_deg, std::uint32_t range_mm) {
    ranges[static_cast<std::size_t>(std::lround((angle_deg + 135.0) / 0.25))] = range_mm;
    return *this;
  }
};

// One beam at an exact angle (radians given directly so boundaries are not blurred by a grid).
struct SingleBeam {
  std::vector<std::uint32_t> ranges;
  double angle_rad;
  RangeScan view() const {
    RangeScan scan;
    scan.angle_min_rad = angle_rad;
    scan.angle_increment_rad = 0.0;
    scan.ranges_mm = ranges;
    return scan;
  }
};

struct PaperCase {
  const char* name;
  double angle_rad;
  std::uint32_t range_mm;
  MovementMode expected;
  const char* rule;
};

class PaperRuleTable : public ::testing::TestWithParam<PaperCase> {};

TEST_P(PaperRuleTable, DecidesAsFigure18) {
  const PaperCase& c = GetParam();
  const SingleBeam beam{{c.range_mm}, c.angle_rad};
  const ObstacleAvoidance policy;
  const Decision d = policy.decide(beam.view());
  EXPECT_EQ(d.mode, c.expected) << relay::to_string(d.mode) << " " << d.explanation.to_string();
  EXPECT_EQ(d.explanation.rule, c.rule);
  ASSERT_TRUE(d.explanation.obstacle.has_value());
  EXPECT_EQ(d.explanation.obstacle->beam_index, 0U);
  EXPECT_DOUBLE_EQ(d.explanation.obstacle->range_mm, c.range_mm);
  EXPECT_DOUBLE_EQ(d.speed_mps, 0.2);
}

// Laser at the middle of the front edge: for a beam straight ahead d2 = range, d1 = 0 and
// theta = 90; for a beam at +90 degrees d1 = range and d2 = 0.
INSTANTIATE_TEST_SUITE_P(
    Boundaries, PaperRuleTable,
    ::testing::Values(PaperCase{"ahead_449", 0.0, 449, MovementMode::kBackward, "paper.d2_back"},
                      PaperCase{"ahead_450", 0.0, 450, MovementMode::kBackward, "paper.d2_back"},
                      PaperCase{"ahead_451_theta_90", 0.0, 451, MovementMode::kAnticlockwise,
                                "paper.theta_anticlockwise"},
                      PaperCase{"ahead_1100", 0.0, 1100, MovementMode::kAnticlockwise,
                                "paper.theta_anticlockwise"},
                      PaperCase{"ahead_1101", 0.0, 1101, MovementMode::kForward, "paper.d2_far"},
                      PaperCase{"left_d1_500", std::numbers::pi / 2, 500, MovementMode::kBackward,
                                "paper.d2_back"},
                      PaperCase{"left_d1_501", std::numbers::pi / 2, 501, MovementMode::kForward,
                                "paper.d1_clear"},
                      PaperCase{"right_d1_501", -std::numbers::pi / 2, 501, MovementMode::kForward,
                                "paper.d1_clear"},
                      PaperCase{"ahead_left_theta_110", 20.0 * kDeg, 800, MovementMode::kClockwise,
                                "paper.theta_clockwise"},
                      PaperCase{"ahead_right_theta_70", -20.0 * kDeg, 800,
                                MovementMode::kAnticlockwise, "paper.theta_anticlockwise"},
                      PaperCase{"far_left_lateral_clear", 40.0 * kDeg, 1000, MovementMode::kForward,
                                "paper.d1_clear"}),
    [](const ::testing::TestParamInfo<PaperCase>& info) { return std::string(info.param.name); });

TEST(ObstacleAvoidance, ComputesTheGeometryOfFigure17) {
  const SingleBeam beam{{800}, 20.0 * kDeg};
  const Decision d = ObstacleAvoidance().decide(beam.view());
  ASSERT_TRUE(d.explanation.obstacle.has_value());
  const ObstaclePoint& p = *d.explanation.obstacle;
  EXPECT_NEAR(p.d1_mm, 800.0 * std::sin(20.0 * kDeg), 1e-9);
  EXPECT_NEAR(p.d2_mm, 800.0 * std::cos(20.0 * kDeg), 1e-9);
  EXPECT_NEAR(p.theta_deg, 110.0, 1e-9);
  EXPECT_NE(d.explanation.to_string().find("rule=paper.theta_clockwise"), std::string::npos);
  EXPECT_NE(d.explanation.to_string().find("d1_mm=273.6"), std::string::npos);
}

TEST(ObstacleAvoidance, UsesTheNearestValidReturnAhead) {
  UstScan scan;
  scan.set(0.0, 2000).set(20.0, 800).set(-60.0, 900);
  const Decision d = ObstacleAvoidance().decide(scan.view());
  ASSERT_TRUE(d.explanation.obstacle.has_value());
  EXPECT_EQ(d.explanation.obstacle->beam_index, 620U);  // +20 degrees
  EXPECT_EQ(d.mode, MovementMode::kClockwise);
  EXPECT_EQ(d.explanation.valid_beams, 3U);
}

TEST(ObstacleAvoidance, IgnoresReturnsBehindTheFrontEdge) {
  UstScan scan;
  scan.set(120.0, 400);  // x = 300 + 400 cos 120 = 100 mm: beside the platform, not ahead
  const Decision d = ObstacleAvoidance().decide(scan.view());
  EXPECT_EQ(d.mode, MovementMode::kForward);
  EXPECT_EQ(d.explanation.rule, "no_obstacle_ahead");
  EXPECT_FALSE(d.explanation.obstacle.has_value());
  EXPECT_EQ(d.explanation.valid_beams, 1U);
}

TEST(ObstacleAvoidance, StopsWhenNoBeamIsValid) {
  const UstScan all_invalid;
  const Decision d = ObstacleAvoidance().decide(all_invalid.view());
  EXPECT_EQ(d.mode, MovementMode::kStop);
  EXPECT_EQ(d.explanation.rule, "no_valid_beam");
  EXPECT_DOUBLE_EQ(d.speed_mps, 0.0);

  const RangeScan empty;
  EXPECT_EQ(ObstacleAvoidance().decide(empty).mode, MovementMode::kStop);

  UstScan beyond_range;
  beyond_range.set(0.0, 65533);  // above DMAX: not a distance either
  EXPECT_EQ(ObstacleAvoidance().decide(beyond_range.view()).explanation.rule, "no_valid_beam");
}

TEST(ObstacleAvoidance, ErrorCodesNeverCountAsNearObstacles) {
  UstScan scan;
  scan.set(0.0, 19).set(10.0, 3000);  // 19 mm is an error code, the real return is at 3 m
  const Decision d = ObstacleAvoidance().decide(scan.view());
  EXPECT_EQ(d.mode, MovementMode::kForward);
  EXPECT_EQ(d.explanation.obstacle->beam_index, 580U);
}

TEST(ObstacleAvoidance, ThresholdsAreConfigurable) {
  PaperThresholds thresholds;
  thresholds.lateral_mm = 300.0;
  const SingleBeam beam{{800}, 30.0 * kDeg};  // d1 = 400
  EXPECT_EQ(ObstacleAvoidance().decide(beam.view()).mode, MovementMode::kClockwise);
  EXPECT_EQ(ObstacleAvoidance({}, thresholds).decide(beam.view()).mode, MovementMode::kForward);
}

TEST(ObstacleAvoidance, MountingOffsetMovesTheReferenceToTheFrontEdge) {
  PlatformConfig centred;
  centred.laser_x_mm = 0.0;  // laser at the platform centre: 300 mm behind the front edge
  const SingleBeam beam{{750}, 0.0};
  const Decision d = ObstacleAvoidance(centred).decide(beam.view());
  EXPECT_DOUBLE_EQ(d.explanation.obstacle->d2_mm, 450.0);
  EXPECT_EQ(d.mode, MovementMode::kBackward);

  PlatformConfig rotated;
  rotated.laser_yaw_rad = std::numbers::pi / 2;  // laser looking left
  const SingleBeam ahead_of_laser{{800}, 0.0};
  EXPECT_NEAR(ObstacleAvoidance(rotated).decide(ahead_of_laser.view()).explanation.obstacle->d1_mm,
              800.0, 1e-9);
}

TEST(ObstacleAvoidance, RandomScansGiveFiniteDecisions) {
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::uint32_t> range(0, 40000);
  const ObstacleAvoidance paper;
  const CorridorPolicy corridor;
  for (int trial = 0; trial < 200; ++trial) {
    UstScan scan;
    for (auto& r : scan.ranges) r = range(rng);
    for (const AvoidancePolicy* policy : {static_cast<const AvoidancePolicy*>(&paper),
                                          static_cast<const AvoidancePolicy*>(&corridor)}) {
      const Decision d = policy->decide(scan.view());
      EXPECT_TRUE(std::isfinite(d.speed_mps));
      EXPECT_FALSE(d.explanation.rule.empty());
      if (d.explanation.obstacle) {
        const ObstaclePoint& p = *d.explanation.obstacle;
        EXPECT_TRUE(std::isfinite(p.d1_mm) && std::isfinite(p.d2_mm) && std::isfinite(p.theta_deg));
        EXPECT_GE(p.theta_deg, 0.0);
        EXPECT_LE(p.theta_deg, 180.0);
      }
    }
  }
}

TEST(CorridorPolicy, LooksAtThePathNotOnlyTheNearestPoint) {
  UstScan scan;
  scan.set(0.0, 800);   // in the path, 800 mm ahead
  scan.set(60.0, 600);  // nearer, but 520 mm to the left: outside the swept width
  EXPECT_EQ(ObstacleAvoidance().decide(scan.view()).explanation.rule, "paper.d1_clear");
  const Decision d = CorridorPolicy().decide(scan.view());
  EXPECT_EQ(d.explanation.obstacle->beam_index, 540U);
  EXPECT_EQ(d.mode, MovementMode::kClockwise);  // the left side holds the nearer return
  EXPECT_EQ(d.explanation.rule, "corridor.turn_clockwise");
}

TEST(CorridorPolicy, ClearCorridorMovesForward) {
  UstScan scan;
  scan.set(80.0, 700).set(-80.0, 700).set(0.0, 5000);
  const Decision far = CorridorPolicy().decide(scan.view());
  EXPECT_EQ(far.mode, MovementMode::kForward);
  EXPECT_EQ(far.explanation.rule, "corridor.forward");

  UstScan sides_only;
  sides_only.set(80.0, 700).set(-80.0, 700);
  EXPECT_EQ(CorridorPolicy().decide(sides_only.view()).explanation.rule, "corridor.clear");
}

TEST(CorridorPolicy, BacksOffAndTurnsTowardsTheFreerSide) {
  UstScan near;
  near.set(5.0, 400);
  EXPECT_EQ(CorridorPolicy().decide(near.view()).mode, MovementMode::kBackward);

  UstScan blocked_right_crowded;
  blocked_right_crowded.set(0.0, 900).set(-45.0, 700);
  const Decision d = CorridorPolicy().decide(blocked_right_crowded.view());
  EXPECT_EQ(d.mode, MovementMode::kAnticlockwise);
  EXPECT_EQ(d.explanation.rule, "corridor.turn_anticlockwise");
}

TEST(CorridorPolicy, BoundariesAreInclusive) {
  CorridorConfig config;
  const SingleBeam at_back{{450}, 0.0};
  EXPECT_EQ(CorridorPolicy({}, config).decide(at_back.view()).mode, MovementMode::kBackward);
  const SingleBeam at_turn{{1100}, 0.0};
  EXPECT_EQ(CorridorPolicy({}, config).decide(at_turn.view()).mode, MovementMode::kAnticlockwise);
  const SingleBeam beyond{{1101}, 0.0};
  EXPECT_EQ(CorridorPolicy({}, config).decide(beyond.view()).mode, MovementMode::kForward);
}

TEST(CorridorPolicy, StopsWhenBlind) {
  const UstScan all_invalid;
  EXPECT_EQ(CorridorPolicy().decide(all_invalid.view()).mode, MovementMode::kStop);
}

TEST(AvoidancePolicyFactory, MakesEitherPolicy) {
  EXPECT_EQ(make_avoidance_policy(PolicyKind::kPaper)->name(), "paper");
  EXPECT_EQ(make_avoidance_policy(PolicyKind::kCorridor)->name(), "corridor");
}

}  // namespace
}  // namespace relay::decision

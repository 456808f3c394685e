// TurnHysteresis: the corridor policy with a latched turn direction, on scans ray cast from
// small hand-made scenes.
#include <gtest/gtest.h>

#include <numbers>
#include <vector>

#include "ray_cast_view.hpp"
#include "relay/decision/corridor_policy.hpp"
#include "relay/decision/obstacle_avoidance.hpp"
#include "relay/decision/turn_hysteresis.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::decision {
namespace {

using relay::MovementMode;
using relay::sim_world::Box;
using relay::sim_world::LaserGeometry;
using relay::sim_world::Scenario;
using relay::sim_world::World;

Box box_at(double x_m, double y_m, double length_m, double width_m) {
  Box box;
  box.pose = {x_m, y_m, 0.0};
  box.length_m = length_m;
  box.width_m = width_m;
  return box;
}

// Robot at the origin facing +x, front edge at x = 0.3 m.
std::vector<std::uint32_t> scan_of(const std::vector<Box>& boxes) {
  Scenario s;
  s.boxes = boxes;
  return World(s).cast_scan();
}

using testing::view_of;

// 800 mm ahead of the front edge, across the path.
const Box kAhead = box_at(1.2, 0.0, 0.2, 0.4);
// Close beside the path on one side, outside the corridor: makes that side the less free one.
const Box kNearLeft = box_at(0.6, 0.45, 0.2, 0.2);
const Box kNearRight = box_at(0.6, -0.45, 0.2, 0.2);

class TurnHysteresisTest : public ::testing::Test {
 protected:
  const std::vector<std::uint32_t> left_crowded_ = scan_of({kAhead, kNearLeft});
  const std::vector<std::uint32_t> right_crowded_ = scan_of({kAhead, kNearRight});
  const std::vector<std::uint32_t> clear_ = scan_of({box_at(6.0, 0.0, 0.2, 0.4)});
  // Blocking at 1300 mm: beyond turn_mm (1100), within turn_mm + the default margin (400).
  const std::vector<std::uint32_t> almost_clear_ = scan_of({box_at(1.7, 0.0, 0.2, 0.4)});
  const std::vector<std::uint32_t> too_close_ = scan_of({box_at(0.6, 0.0, 0.2, 0.4)});
};

TEST_F(TurnHysteresisTest, ScenesProvokeTheStatelessDecisionsTheTestsRelyOn) {
  const CorridorPolicy stateless;
  EXPECT_EQ(stateless.decide(view_of(left_crowded_)).mode, MovementMode::kClockwise);
  EXPECT_EQ(stateless.decide(view_of(right_crowded_)).mode, MovementMode::kAnticlockwise);
  EXPECT_EQ(stateless.decide(view_of(clear_)).mode, MovementMode::kForward);
  EXPECT_EQ(stateless.decide(view_of(almost_clear_)).explanation.rule, "corridor.forward");
  EXPECT_EQ(stateless.decide(view_of(too_close_)).mode, MovementMode::kBackward);
}

TEST_F(TurnHysteresisTest, KeepsTheFirstTurnDirectionWhenTheFreerSideFlips) {
  TurnHysteresis policy;
  const Decision first = policy.decide(view_of(left_crowded_), 0.0);
  EXPECT_EQ(first.mode, MovementMode::kClockwise);
  EXPECT_EQ(policy.latched_turn(), MovementMode::kClockwise);
  const Decision second = policy.decide(view_of(right_crowded_), 0.1);
  EXPECT_EQ(second.mode, MovementMode::kClockwise);
  EXPECT_EQ(second.explanation.rule, "corridor.hold_clockwise");
  EXPECT_GT(second.speed_mps, 0.0);
}

TEST_F(TurnHysteresisTest, HoldsTheTurnForTheDwellTimeAndUntilClearByTheMargin) {
  TurnHysteresisConfig config;
  config.min_dwell_s = 1.0;
  TurnHysteresis policy({}, {}, config);
  ASSERT_EQ(policy.decide(view_of(left_crowded_), 10.0).mode, MovementMode::kClockwise);
  // Clear, but the turn began only 0.5 s ago.
  EXPECT_EQ(policy.decide(view_of(clear_), 10.5).explanation.rule, "corridor.hold_clockwise");
  // Past the dwell time, but the blocking point is within the clear margin.
  EXPECT_EQ(policy.decide(view_of(almost_clear_), 12.0).explanation.rule,
            "corridor.hold_clockwise");
  ASSERT_TRUE(policy.latched_turn().has_value());
  // Clear by the margin after the dwell time: forward, latch released.
  EXPECT_EQ(policy.decide(view_of(clear_), 12.1).mode, MovementMode::kForward);
  EXPECT_FALSE(policy.latched_turn().has_value());
  // The next obstacle may be avoided on the other side.
  EXPECT_EQ(policy.decide(view_of(right_crowded_), 12.2).mode, MovementMode::kAnticlockwise);
}

TEST_F(TurnHysteresisTest, BackingOffAndBlindnessPassThroughWhileLatched) {
  TurnHysteresis policy;
  ASSERT_EQ(policy.decide(view_of(left_crowded_), 0.0).mode, MovementMode::kClockwise);
  EXPECT_EQ(policy.decide(view_of(too_close_), 0.1).mode, MovementMode::kBackward);
  const std::vector<std::uint32_t> blind(LaserGeometry::kBeams, 1);
  const Decision stop = policy.decide(view_of(blind), 0.2);
  EXPECT_EQ(stop.mode, MovementMode::kStop);
  EXPECT_EQ(stop.explanation.rule, "no_valid_beam");
  EXPECT_EQ(policy.latched_turn(), MovementMode::kClockwise);
  policy.reset();
  EXPECT_FALSE(policy.latched_turn().has_value());
}

TEST_F(TurnHysteresisTest, StrafingEvasionMovesSidewaysToTheLatchedSide) {
  TurnHysteresisConfig config;
  config.evasion = TurnHysteresisConfig::Evasion::kStrafe;
  config.side_stop_mm = 100.0;  // the near boxes are ~125 mm from the platform's sides
  TurnHysteresis policy({}, {}, config);
  const Decision first = policy.decide(view_of(left_crowded_), 0.0);
  EXPECT_EQ(first.mode, MovementMode::kRight);
  EXPECT_EQ(first.explanation.rule, "corridor.strafe_right");
  const Decision held = policy.decide(view_of(scan_of({kAhead})), 0.1);
  EXPECT_EQ(held.mode, MovementMode::kRight);
  EXPECT_EQ(held.explanation.rule, "corridor.hold_strafe_right");
}

TEST_F(TurnHysteresisTest, StrafingChangesSidesOnlyWhenTheLatchedSideIsBlocked) {
  TurnHysteresisConfig config;
  config.evasion = TurnHysteresisConfig::Evasion::kStrafe;
  config.side_stop_mm = 300.0;
  TurnHysteresis policy({}, {}, config);
  // Latch clockwise (right) on a scene whose right side is free.
  const Decision first = policy.decide(view_of(left_crowded_), 0.0);
  ASSERT_EQ(first.mode, MovementMode::kRight);
  // Now the right side is crowded within side_stop_mm, the left is free: change sides.
  const Decision other = policy.decide(view_of(right_crowded_), 0.1);
  EXPECT_EQ(other.mode, MovementMode::kLeft);
  EXPECT_EQ(other.explanation.rule, "corridor.strafe_left");
  EXPECT_EQ(policy.latched_turn(), MovementMode::kAnticlockwise);
  // Both sides crowded: wait.
  const Decision wait = policy.decide(view_of(scan_of({kAhead, kNearLeft, kNearRight})), 0.2);
  EXPECT_EQ(wait.mode, MovementMode::kStop);
  EXPECT_EQ(wait.explanation.rule, "corridor.side_blocked");
}

TEST(PaperPolicy, StaysStateless) {
  // The paper's rule keeps no memory: the same scan gives the same decision whatever came before.
  const ObstacleAvoidance paper;
  const auto a = scan_of({kAhead, kNearLeft});
  const auto b = scan_of({kAhead, kNearRight});
  const Decision before = paper.decide(view_of(b));
  (void)paper.decide(view_of(a));
  EXPECT_EQ(paper.decide(view_of(b)).mode, before.mode);
  EXPECT_EQ(paper.decide(view_of(b)).explanation.rule, before.explanation.rule);
}

}  // namespace
}  // namespace relay::decision

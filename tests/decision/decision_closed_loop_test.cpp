// The paper's rule driving the simulated platform in the simulated world: scans from the ray
// caster, decisions from the policy, motion integrated by the world. No network, no clock.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <numbers>
#include <string>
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
using relay::sim_world::Wall;
using relay::sim_world::World;

// The movement modes the policies emit, as body twists (turns at 0.2 m/s on a 0.375 m lever).
relay::Twist twist_for(const Decision& d) {
  switch (d.mode) {
    case MovementMode::kForward:
      return {d.speed_mps, 0.0, 0.0};
    case MovementMode::kBackward:
      return {-d.speed_mps, 0.0, 0.0};
    case MovementMode::kAnticlockwise:
      return {0.0, 0.0, d.speed_mps / 0.375};
    case MovementMode::kClockwise:
      return {0.0, 0.0, -d.speed_mps / 0.375};
    case MovementMode::kLeft:
      return {0.0, d.speed_mps, 0.0};
    case MovementMode::kRight:
      return {0.0, -d.speed_mps, 0.0};
    default:
      return {};
  }
}

using testing::view_of;

struct DriveResult {
  bool collided = false;
  double min_clearance_m = 0.0;
  std::map<std::string, int> rules;
  int count(const std::string& rule) const {
    const auto it = rules.find(rule);
    return it == rules.end() ? 0 : it->second;
  }
};

DriveResult drive(World& world, const AvoidancePolicy& policy, double seconds) {
  DriveResult run;
  const double dt = 0.025;  // one scan per UST-10LX period
  for (int i = 0; i < static_cast<int>(seconds / dt); ++i) {
    const auto ranges = world.cast_scan();
    const Decision d = policy.decide(view_of(ranges));
    ++run.rules[d.explanation.rule];
    world.step(dt, twist_for(d));
  }
  run.collided = world.collided_since_start();
  run.min_clearance_m = world.min_clearance_seen_m();
  return run;
}

TEST(ClosedLoop, PaperRuleTurnsAwayFromAWallAhead) {
  Scenario s;
  s.walls.push_back(Wall{{1.3, -3.0}, {1.3, 3.0}});
  World world(s);
  const DriveResult run = drive(world, ObstacleAvoidance(), 20.0);
  EXPECT_FALSE(run.collided);
  EXPECT_GT(run.min_clearance_m, 0.0);
  EXPECT_GT(run.count("paper.theta_anticlockwise") + run.count("paper.theta_clockwise"), 0);
  // It ends up facing away from the wall rather than pushing into it.
  EXPECT_LT(world.robot_pose().x_m, 1.0);
}

TEST(ClosedLoop, PaperRuleBacksOffFromAnObstacleThatIsTooClose) {
  Scenario s;
  Box box;
  box.pose = {0.6, 0.0, 0.0};  // 100 mm in front of the front edge
  box.length_m = 0.2;
  box.width_m = 0.6;
  s.boxes.push_back(box);
  World world(s);
  const DriveResult run = drive(world, ObstacleAvoidance(), 2.0);
  EXPECT_FALSE(run.collided);
  EXPECT_GT(run.count("paper.d2_back"), 0);
  EXPECT_LT(world.robot_pose().x_m, 0.0);
}

TEST(ClosedLoop, CorridorPolicyAvoidsTheShippedCorridorScenario) {
  Scenario s = relay::sim_world::load_scenario(std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) /
                                               "corridor.json");
  World world(s);
  const DriveResult run = drive(world, CorridorPolicy(), 30.0);
  EXPECT_FALSE(run.collided) << "min clearance " << run.min_clearance_m;
}

// Times the evasion side changed (left turn/strafe after right or the reverse): dithering.
int side_changes(const std::vector<MovementMode>& modes) {
  int changes = 0;
  int last_side = 0;
  for (const MovementMode m : modes) {
    const int side = (m == MovementMode::kAnticlockwise || m == MovementMode::kLeft) ? 1
                     : (m == MovementMode::kClockwise || m == MovementMode::kRight)  ? -1
                                                                                     : 0;
    if (side == 0) continue;
    if (last_side != 0 && side != last_side) ++changes;
    last_side = side;
  }
  return changes;
}

template <typename Decide>
std::vector<MovementMode> drive_modes(World& world, double seconds, Decide decide) {
  std::vector<MovementMode> modes;
  const double dt = 0.025;
  for (int i = 0; i < static_cast<int>(seconds / dt); ++i) {
    const auto ranges = world.cast_scan();
    const Decision d = decide(view_of(ranges), world.time_s());
    modes.push_back(d.mode);
    world.step(dt, twist_for(d));
  }
  return modes;
}

Scenario shipped_corridor() {
  return relay::sim_world::load_scenario(std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) /
                                         "corridor.json");
}

// The scene the dithering was first seen in: a 2 m corridor with a box shuttling right across
// it, 2 m ahead.
Scenario crossing_box_corridor() {
  Scenario s;
  s.walls.push_back(Wall{{-1.0, 1.0}, {8.0, 1.0}});
  s.walls.push_back(Wall{{-1.0, -1.0}, {8.0, -1.0}});
  Box box;
  box.pose = {2.0, -0.5, 0.0};
  box.length_m = 0.4;
  box.width_m = 0.3;
  box.motion.kind = relay::sim_world::Motion::Kind::kBackAndForth;
  box.motion.points_m = {{2.0, 0.5}};
  box.motion.speed_mps = 0.2;
  s.boxes.push_back(box);
  return s;
}

TEST(ClosedLoop, TurnHysteresisStopsTheSideToSideDithering) {
  World stateless_world(crossing_box_corridor());
  const CorridorPolicy stateless;
  const auto stateless_modes = drive_modes(
      stateless_world, 30.0, [&](const RangeScan& scan, double) { return stateless.decide(scan); });
  World latched_world(crossing_box_corridor());
  TurnHysteresis latched;
  const auto latched_modes = drive_modes(latched_world, 30.0, [&](const RangeScan& scan, double t) {
    return latched.decide(scan, t);
  });
  std::cout << "[ figures  ] side changes in 30 s: stateless " << side_changes(stateless_modes)
            << ", with hysteresis " << side_changes(latched_modes) << "\n";
  ASSERT_GT(side_changes(stateless_modes), 10) << "the scene no longer provokes dithering";
  EXPECT_LT(side_changes(latched_modes) * 5, side_changes(stateless_modes))
      << side_changes(latched_modes) << " side changes with hysteresis, "
      << side_changes(stateless_modes) << " without";
  EXPECT_FALSE(latched_world.collided_since_start());
}

TEST(ClosedLoop, StrafingHysteresisDrivesThroughTheCorridorKeepingTheSafetyDistance) {
  World world(shipped_corridor());
  CorridorConfig corridor;
  corridor.side_margin_mm = 500.0;  // 450 mm safety distance beside the path, plus noise
  corridor.back_mm = 600.0;
  TurnHysteresisConfig config;
  config.evasion = TurnHysteresisConfig::Evasion::kStrafe;
  config.min_dwell_s = 2.0;
  TurnHysteresis policy({}, corridor, config);
  const double start_x = world.robot_pose().x_m;
  std::vector<MovementMode> modes;
  for (int i = 0; i < 90 * 40 && world.robot_pose().x_m < 7.5; ++i) {
    const auto ranges = world.cast_scan();
    const Decision d = policy.decide(view_of(ranges), world.time_s());
    modes.push_back(d.mode);
    world.step(0.025, twist_for(d));
  }
  EXPECT_GE(world.robot_pose().x_m, 7.5)
      << "no forward progress, stuck at x = " << world.robot_pose().x_m << " from " << start_x;
  EXPECT_FALSE(world.collided_since_start());
  EXPECT_GE(world.min_clearance_seen_m(), 0.450);
  EXPECT_NE(std::find(modes.begin(), modes.end(), MovementMode::kLeft) == modes.end() &&
                std::find(modes.begin(), modes.end(), MovementMode::kRight) == modes.end(),
            true)
      << "it never had to evade";
}

}  // namespace
}  // namespace relay::decision

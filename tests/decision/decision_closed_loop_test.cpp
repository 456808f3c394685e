// The paper's rule driving the simulated platform in the simulated world: scans from the ray
// caster, decisions from the policy, motion integrated by the world. No network, no clock.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <numbers>
#include <string>

#include "relay/decision/corridor_policy.hpp"
#include "relay/decision/obstacle_avoidance.hpp"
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
    default:
      return {};
  }
}

RangeScan view_of(const std::vector<std::uint32_t>& ranges) {
  RangeScan scan;
  scan.angle_min_rad = LaserGeometry::angle_rad(LaserGeometry::kFirstStep);
  scan.angle_increment_rad = 2.0 * std::numbers::pi / LaserGeometry::kStepsPerTurn;
  scan.ranges_mm = ranges;
  return scan;
}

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

}  // namespace
}  // namespace relay::decision

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "relay/sim_world/scenario.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_world {
namespace {

using nlohmann::json;

// The key a ScenarioError names, or "<no error>" when the document was accepted.
std::string error_key(const json& document) {
  try {
    parse_scenario(document);
  } catch (const ScenarioError& e) {
    return e.key();
  }
  return "<no error>";
}

json minimal() {
  return json::object();
}

TEST(ScenarioParsing, AcceptsAMinimalAndAFullDocument) {
  EXPECT_EQ(error_key(minimal()), "<no error>");
  const json full = json::parse(R"({
    "name": "full",
    "robot": {"start": {"x_m": 1, "y_m": 2, "yaw_rad": 0.5}, "length_m": 0.6, "width_m": 0.45},
    "laser": {"mount": {"x_m": 0.3}, "noise_stddev_mm": 5, "seed": 3, "max_range_mm": 10000},
    "walls": [{"from_m": [0, 0], "to_m": [1, 0]}],
    "boxes": [{"center_m": [2, 0], "length_m": 0.4, "width_m": 0.3, "yaw_rad": 0.1,
               "motion": {"type": "back_and_forth", "to_m": [2, 1], "speed_mps": 0.2}}],
    "circles": [{"center_m": [3, 0], "radius_m": 0.1,
                 "motion": {"type": "waypoints", "waypoints_m": [[3, 1], [4, 1]],
                            "speed_mps": 0.5, "loop": false}}]
  })");
  const Scenario s = parse_scenario(full);
  EXPECT_EQ(s.name, "full");
  EXPECT_DOUBLE_EQ(s.robot.start.yaw_rad, 0.5);
  EXPECT_EQ(s.laser.max_range_mm, 10000U);
  ASSERT_EQ(s.boxes.size(), 1U);
  EXPECT_EQ(s.boxes[0].motion.kind, Motion::Kind::kBackAndForth);
  ASSERT_EQ(s.circles.size(), 1U);
  EXPECT_FALSE(s.circles[0].motion.loop);
  EXPECT_EQ(s.circles[0].motion.points_m.size(), 2U);
}

TEST(ScenarioParsing, RejectsUnknownKeysByPath) {
  EXPECT_EQ(error_key(json{{"wals", json::array()}}), "wals");
  EXPECT_EQ(error_key(json::parse(R"({"robot": {"colour": "red"}})")), "robot.colour");
  EXPECT_EQ(error_key(json::parse(R"({"robot": {"start": {"z_m": 1}}})")), "robot.start.z_m");
  EXPECT_EQ(error_key(json::parse(
                R"({"boxes": [{"center_m": [0,0], "length_m": 1, "width_m": 1, "mass": 3}]})")),
            "boxes[0].mass");
  EXPECT_EQ(error_key(json::parse(R"({"circles": [{"center_m": [0,0], "radius_m": 1,
            "motion": {"type": "static", "speed_mps": 1}}]})")),
            "circles[0].motion.speed_mps");
}

TEST(ScenarioParsing, RejectsMissingRequiredKeys) {
  EXPECT_EQ(error_key(json::parse(R"({"walls": [{"from_m": [0, 0]}]})")), "walls[0].to_m");
  EXPECT_EQ(error_key(json::parse(R"({"boxes": [{"center_m": [0, 0], "length_m": 1}]})")),
            "boxes[0].width_m");
  EXPECT_EQ(error_key(json::parse(R"({"circles": [{"center_m": [0,0], "radius_m": 1,
            "motion": {"type": "back_and_forth", "speed_mps": 1}}]})")),
            "circles[0].motion.to_m");
}

TEST(ScenarioParsing, RejectsBadValues) {
  EXPECT_EQ(error_key(json::parse(R"({"circles": [{"center_m": [0, 0], "radius_m": -1}]})")),
            "circles[0].radius_m");
  EXPECT_EQ(error_key(json::parse(R"({"walls": [{"from_m": "origin", "to_m": [1, 0]}]})")),
            "walls[0].from_m");
  EXPECT_EQ(error_key(json::parse(R"({"walls": [{"from_m": [0, "a"], "to_m": [1, 0]}]})")),
            "walls[0].from_m[1]");
  EXPECT_EQ(error_key(json::parse(R"({"walls": [{"from_m": [1, 1], "to_m": [1, 1]}]})")),
            "walls[0]");
  EXPECT_EQ(error_key(json::parse(R"({"circles": [{"center_m": [0,0], "radius_m": 1,
            "motion": {"type": "teleport", "speed_mps": 1}}]})")),
            "circles[0].motion.type");
  EXPECT_EQ(error_key(json::parse(R"({"circles": [{"center_m": [0,0], "radius_m": 1,
            "motion": {"type": "waypoints", "waypoints_m": [], "speed_mps": 1}}]})")),
            "circles[0].motion.waypoints_m");
  EXPECT_EQ(error_key(json::parse(R"({"circles": [{"center_m": [0,0], "radius_m": 1,
            "motion": {"type": "back_and_forth", "to_m": [1, 1], "speed_mps": 0}}]})")),
            "circles[0].motion.speed_mps");
  EXPECT_EQ(error_key(json::parse(R"({"laser": {"no_return_code": 25}})")), "laser.no_return_code");
  EXPECT_EQ(error_key(json::parse(R"({"laser": {"seed": -1}})")), "laser.seed");
  EXPECT_EQ(error_key(json::parse(R"({"laser": {"max_range_mm": 300000}})")), "laser.max_range_mm");
  EXPECT_EQ(error_key(json::parse(R"({"robot": {"width_m": 0}})")), "robot.width_m");
  EXPECT_EQ(error_key(json::parse(R"({"name": 3})")), "name");
  EXPECT_EQ(error_key(json::parse(R"({"walls": {}})")), "walls");
  EXPECT_EQ(error_key(json::array()), "");
}

TEST(ScenarioParsing, ReportsUnreadableFiles) {
  EXPECT_THROW(load_scenario("/nonexistent/scenario.json"), ScenarioError);
  const auto path = std::filesystem::temp_directory_path() / "relay_sim_world_not_json.json";
  std::ofstream(path) << "{ this is not json";
  try {
    load_scenario(path);
    FAIL() << "accepted a file that is not JSON";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

// The text as a whole, strictly: what nlohmann would accept silently or answer with its own
// exception is a ScenarioError naming the key, and a scenario error is a usage error (exit 2).
TEST(ScenarioParsing, DuplicateKeysAndOverflowingNumbersNameTheirKey) {
  const auto key_of = [](const std::string& text) -> std::string {
    try {
      parse_scenario_text(text, "scenario file 'x.json'");
    } catch (const ScenarioError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
      return e.key();
    }
    return "<no error>";
  };
  EXPECT_EQ(key_of(R"({"walls": [{"from_m": [0, 0], "to_m": [1, 0], "to_m": [2, 0]}]})"),
            "walls[0].to_m");
  EXPECT_EQ(key_of(R"({"name": "a", "name": "b"})"), "name");
  EXPECT_EQ(key_of(R"({"circles": [{"center_m": [0, 1e400], "radius_m": 1}]})"),
            "circles[0].center_m[1]");
  EXPECT_EQ(key_of(R"({"laser": {"seed": 18446744073709551616}})"), "laser.seed");
  EXPECT_EQ(key_of(R"({"laser": {"seed": 2.5}})"), "laser.seed");
  EXPECT_EQ(key_of(R"({"walls": [)"), "");
  EXPECT_EQ(key_of(R"({"laser": {"seed": 4294967295}})"), "<no error>");
  // A string value quoted in the message is escaped: a newline in it must not start a second
  // line of the one-line error (found by the sim_scenario fuzz target).
  const std::string bad_motion =
      R"({"boxes": [{"center_m": [1, 0], "length_m": 0.4, "width_m": 0.3, "yaw_rad": 0,)"
      R"( "motion": {"type": "back_\nd_forth", "to_m": [1, 1], "speed_mps": 0.2}}]})";
  EXPECT_EQ(key_of(bad_motion), "boxes[0].motion.type");
  try {
    parse_scenario_text(bad_motion, "scenario file 'x.json'");
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(R"('back_\nd_forth')"), std::string::npos) << e.what();
  }
  const cli::UsageError& as_usage = ScenarioError("k", "bad");
  EXPECT_STREQ(as_usage.what(), "k: bad");
}

TEST(ScenarioParsing, ADirectoryIsNoScenarioFile) {
  const auto dir = std::filesystem::temp_directory_path() / "relay_sim_world_a_directory";
  std::filesystem::create_directories(dir);
  try {
    load_scenario(dir);
    ADD_FAILURE() << "loaded a directory";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string() + ": is a directory"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(ScenarioParsing, ShippedScenariosLoad) {
  for (const char* name : {"corridor.json", "wall_ahead.json"}) {
    const auto path = std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) / name;
    EXPECT_NO_THROW(World::load(path)) << path;
  }
}

Scenario wall_at(double x_m) {
  Scenario s;
  s.walls.push_back(Wall{{x_m, -5.0}, {x_m, 5.0}});
  return s;
}

TEST(RayCasting, AWallOneMetreAheadReadsAboutOneMetreAtTheCentreBeam) {
  World world(wall_at(1.3));  // laser at x = 0.3 m
  const auto ranges = world.cast_scan();
  ASSERT_EQ(ranges.size(), LaserGeometry::kBeams);
  EXPECT_EQ(ranges[540], 1000U);
  // 30 degrees off the axis the same wall is 1000 / cos 30 away.
  EXPECT_NEAR(ranges[540 + 120], 1000.0 / std::cos(30.0 * std::numbers::pi / 180.0), 1.0);
  EXPECT_NEAR(ranges[540 - 120], 1000.0 / std::cos(30.0 * std::numbers::pi / 180.0), 1.0);
  // Behind the laser there is nothing: the no-return code.
  EXPECT_EQ(ranges[0], world.scenario().laser.no_return_code);
  EXPECT_EQ(ranges[1080], world.scenario().laser.no_return_code);
}

TEST(RayCasting, ABoxToTheLeftAppearsOnlyInTheLeftBeams) {
  Scenario s;
  Box box;
  box.pose = {0.3, 1.0, 0.0};  // 1 m to the left of the laser
  box.length_m = 0.4;
  box.width_m = 0.2;
  s.boxes.push_back(box);
  World world(s);
  const auto ranges = world.cast_scan();
  const std::uint32_t none = s.laser.no_return_code;
  // Step 540 + 360 points +90 degrees (left): the box's near face is 0.9 m away.
  EXPECT_EQ(ranges[900], 900U);
  for (int step = 0; step <= 540; ++step) EXPECT_EQ(ranges[step], none) << step;
  int hits = 0;
  for (int step = 541; step <= 1080; ++step) hits += ranges[step] != none;
  EXPECT_GT(hits, 10);
}

TEST(RayCasting, CirclesAndRotatedBoxesAreHit) {
  Scenario s;
  s.circles.push_back(Circle{{2.3, 0.0}, 0.5, {}});
  World world(s);
  EXPECT_NEAR(*world.cast_ray_m(0.0), 1.5, 1e-9);
  Scenario rotated;
  Box diamond;
  diamond.pose = {2.3, 0.0, std::numbers::pi / 4};
  diamond.length_m = 1.0;
  diamond.width_m = 1.0;
  rotated.boxes.push_back(diamond);
  World world2(rotated);
  EXPECT_NEAR(*world2.cast_ray_m(0.0), 2.0 - std::sqrt(0.5), 1e-9);
}

TEST(RayCasting, NoiseIsSeededAndBounded) {
  Scenario s = wall_at(3.3);
  s.laser.noise_stddev_mm = 30.0;
  s.laser.seed = 99;
  World a(s);
  World b(s);
  const auto scan_a = a.cast_scan();
  EXPECT_EQ(scan_a, b.cast_scan());
  int differing = 0;
  for (int step = 400; step <= 680; ++step) {
    const double exact = *a.cast_ray_m(LaserGeometry::angle_rad(step)) * 1000.0;
    EXPECT_LE(std::abs(scan_a[step] - exact), 40.5) << step;
    differing += std::abs(scan_a[step] - exact) > 1.0;
  }
  EXPECT_GT(differing, 100);
}

TEST(RayCasting, ReturnsBeyondMaximumRangeAreNoReturns) {
  Scenario s = wall_at(40.3);
  World world(s);
  EXPECT_EQ(world.cast_scan()[540], s.laser.no_return_code);
}

TEST(Motion, BackAndForthObstaclesMoveAndReturn) {
  Scenario s;
  Box box;
  box.pose = {2.0, -0.5, 0.0};
  box.length_m = 0.4;
  box.width_m = 0.3;
  box.motion.kind = Motion::Kind::kBackAndForth;
  box.motion.points_m = {{2.0, 0.5}};
  box.motion.speed_mps = 0.2;
  s.boxes.push_back(box);
  World world(s);
  EXPECT_DOUBLE_EQ(world.box_pose(0).y_m, -0.5);
  world.advance_time(1.0);
  EXPECT_NEAR(world.box_pose(0).y_m, -0.3, 1e-12);
  world.advance_time(4.0);  // 1.0 m travelled: at the far end
  EXPECT_NEAR(world.box_pose(0).y_m, 0.5, 1e-12);
  world.advance_time(2.5);  // half way back
  EXPECT_NEAR(world.box_pose(0).y_m, 0.0, 1e-12);
  world.advance_time(2.5);
  EXPECT_NEAR(world.box_pose(0).y_m, -0.5, 1e-12);
}

TEST(Motion, WaypointPathsLoopOrStop) {
  Motion path;
  path.kind = Motion::Kind::kWaypoints;
  path.points_m = {{1.0, 0.0}, {1.0, 1.0}};
  path.speed_mps = 1.0;
  path.loop = false;
  EXPECT_EQ(position_on_motion(path, {0, 0}, 1.5), (Vec2{1.0, 0.5}));
  EXPECT_EQ(position_on_motion(path, {0, 0}, 10.0), (Vec2{1.0, 1.0}));
  path.loop = true;  // 1 + 1 + sqrt(2) around
  const Vec2 p = position_on_motion(path, {0, 0}, 2.0 + std::sqrt(2.0) + 0.25);
  EXPECT_NEAR(p.x, 0.25, 1e-9);
  EXPECT_NEAR(p.y, 0.0, 1e-9);
}

TEST(Motion, MovingObstaclesChangeTheScan) {
  Scenario s = load_scenario(std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) / "corridor.json");
  s.laser.noise_stddev_mm = 0.0;  // only the motion may change the scan
  World world(s);
  const auto unchanged = world.cast_scan();
  EXPECT_EQ(unchanged, world.cast_scan());
  const auto before = world.cast_scan();
  world.advance_time(2.5);
  const auto after = world.cast_scan();
  EXPECT_NE(before, after);
}

TEST(RobotMotion, IntegratesABodyTwist) {
  World world{Scenario{}};
  world.step(1.0, relay::Twist{0.2, 0.0, 0.0});
  EXPECT_NEAR(world.robot_pose().x_m, 0.2, 1e-12);
  world.set_robot_pose({0.0, 0.0, std::numbers::pi / 2});
  world.step(2.0, relay::Twist{0.0, 0.1, 0.0});  // "left" of a robot facing +y is -x
  EXPECT_NEAR(world.robot_pose().x_m, -0.2, 1e-12);
  EXPECT_NEAR(world.robot_pose().y_m, 0.0, 1e-12);
  world.set_robot_pose({});
  for (int i = 0; i < 100; ++i) world.step(0.01, relay::Twist{0.0, 0.0, std::numbers::pi / 2});
  EXPECT_NEAR(world.robot_pose().yaw_rad, std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(world.laser_pose().x_m, 0.0, 1e-9);
  EXPECT_NEAR(world.laser_pose().y_m, 0.3, 1e-9);
  EXPECT_THROW(world.step(-1.0, {}), std::invalid_argument);
}

TEST(RobotMotion, DetectsCollisionAndTracksClearance) {
  World world(wall_at(1.0));  // front edge at 0.3 m: 0.7 m clearance
  EXPECT_NEAR(world.robot_clearance_m(), 0.7, 1e-12);
  EXPECT_FALSE(world.robot_collides());
  StepResult r{};
  for (int i = 0; i < 40; ++i) r = world.step(0.1, relay::Twist{0.2, 0.0, 0.0});
  EXPECT_TRUE(r.collision);
  EXPECT_TRUE(world.collided_since_start());
  EXPECT_DOUBLE_EQ(world.min_clearance_seen_m(), 0.0);
  world.set_robot_pose({});
  EXPECT_FALSE(world.robot_collides());
  EXPECT_DOUBLE_EQ(world.min_clearance_seen_m(), 0.0);
}

TEST(RobotMotion, CircleAndBoxCollisions) {
  Scenario s;
  s.circles.push_back(Circle{{0.5, 0.0}, 0.25, {}});
  World world(s);
  EXPECT_TRUE(world.robot_collides());  // front edge at 0.3, circle reaches back to 0.25
  world.set_robot_pose({-0.2, 0.0, 0.0});
  EXPECT_NEAR(world.robot_clearance_m(), 0.15, 1e-12);
}

}  // namespace
}  // namespace relay::sim_world

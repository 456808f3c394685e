// RobotSimulator: the world follows the simulated drives. The drives are commanded the way the
// robot's lower computer commands them (relay::canopen::DriveBus, CiA 402 bring-up, RPDO
// targets), over an in-memory CAN bus, in real time.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "command_outcome.hpp"
#include "loopback_transport.hpp"
#include "png_check.hpp"
#include "relay/canopen/drive_bus.hpp"
#include "relay/sim_robot/path_plot.hpp"
#include "relay/sim_robot/robot_simulator.hpp"
#include "relay/sim_robot/run_summary.hpp"
#include "relay/sim_robot/scan_plot.hpp"
#include "run_until.hpp"

namespace relay::sim_robot {
namespace {

using namespace std::chrono_literals;

using relay::test::run_for;
using relay::test::run_until;

relay::canopen::DriveConfig fast_drive_config() {
  relay::canopen::DriveConfig config;
  config.heartbeat_producer_ms = 20;
  config.heartbeat_timeout = 200ms;
  config.tpdo1_event_timer_ms = 20;
  config.sdo_timeout = 100ms;
  config.state_timeout = 300ms;
  config.profile_acceleration_rpm_per_s = 20000.0;
  config.profile_deceleration_rpm_per_s = 20000.0;
  return config;
}

relay::sim_world::Scenario open_floor() {
  relay::sim_world::Scenario s;
  s.name = "open floor";
  s.walls.push_back({{3.0, -2.0}, {3.0, 2.0}});
  return s;
}

class RobotSimulatorTest : public ::testing::TestWithParam<std::vector<std::uint8_t>> {
 protected:
  void SetUp() override {
    spdlog::set_level(spdlog::level::warn);
    RobotSimulatorConfig config;
    config.laser_port = 0;
    config.drives.tick_period = 2ms;
    config.drives.drive.heartbeat_ms = 20;
    config.inverted_nodes = GetParam();
    robot_.emplace(io_, open_floor(), config);
    robot_->drives().attach(bus_.devices());
    relay::canopen::DriveBusConfig bus_config;
    bus_config.drive = fast_drive_config();
    bus_config.inverted_nodes = GetParam();
    master_.emplace(io_, bus_.master(), bus_config);
    master_->open();
    robot_->start();
    std::optional<std::vector<relay::canopen::DriveFault>> failures;
    master_->bring_up([&](const auto& f) { failures = f; });
    ASSERT_TRUE(run_until(io_, [&] { return failures.has_value(); })) << "bring-up hung";
    ASSERT_TRUE(failures->empty()) << "bring-up failed";
  }
  void TearDown() override {
    if (master_) master_->close();
    if (robot_) robot_->stop();
  }

  void command(relay::MovementMode mode, double speed_mps) {
    const auto rpm = kinematics_.motor_rpm_for_mode(mode, speed_mps);
    ASSERT_TRUE(rpm.has_value());
    ASSERT_TRUE(master_->set_target_rpm(rpm->speeds.motor_rpm));
  }

  boost::asio::io_context io_;
  relay::test::LoopbackBus bus_{io_};
  relay::mecanum::MecanumKinematics kinematics_;
  std::optional<RobotSimulator> robot_;
  std::optional<relay::canopen::DriveBus> master_;
};

TEST_P(RobotSimulatorTest, ThePlatformFollowsTheCommandedWheels) {
  const relay::sim_world::Pose2D start = robot_->world().robot_pose();
  command(relay::MovementMode::kForward, 0.2);
  run_for(io_, 1000ms);
  const relay::sim_world::Pose2D after_forward = robot_->world().robot_pose();
  EXPECT_NEAR(robot_->last_twist().vx_mps, 0.2, 0.01);
  // About 0.2 m in a second, less the ramp; straight, no turn.
  EXPECT_GT(after_forward.x_m - start.x_m, 0.1);
  EXPECT_LT(after_forward.x_m - start.x_m, 0.25);
  EXPECT_NEAR(after_forward.y_m, start.y_m, 0.005);
  EXPECT_NEAR(after_forward.yaw_rad, start.yaw_rad, 0.005);

  command(relay::MovementMode::kLeft, 0.2);  // Mecanum: sideways, heading kept
  run_for(io_, 800ms);
  const relay::sim_world::Pose2D after_left = robot_->world().robot_pose();
  EXPECT_GT(after_left.y_m - after_forward.y_m, 0.05);
  EXPECT_NEAR(after_left.yaw_rad, start.yaw_rad, 0.01);

  master_->stop();
  run_for(io_, 300ms);
  EXPECT_NEAR(robot_->last_twist().vx_mps, 0.0, 1e-6);
  EXPECT_NEAR(robot_->last_twist().vy_mps, 0.0, 1e-6);

  const RunSummary summary = robot_->summary();
  EXPECT_EQ(summary.collisions, 0u);
  EXPECT_GT(summary.distance_m, 0.15);
  EXPECT_NEAR(summary.final_pose.x_m, robot_->world().robot_pose().x_m, 1e-12);
  // The wall 3 m ahead is the nearest obstacle.
  EXPECT_GT(summary.min_clearance_mm, 2000.0);
  EXPECT_LT(summary.min_clearance_mm, 2700.0);
  EXPECT_GT(robot_->trajectory().samples().size(), 10u);
}

INSTANTIATE_TEST_SUITE_P(Mounting, RobotSimulatorTest,
                         ::testing::Values(std::vector<std::uint8_t>{},
                                           std::vector<std::uint8_t>{2, 4}),
                         [](const auto& info) {
                           return info.param.empty() ? std::string("AllAlike")
                                                     : std::string("RightSideMirrored");
                         });

TEST(RobotSimulatorConfig, RefusesNodeListsThatAreNotAMecanumPlatform) {
  boost::asio::io_context io;
  RobotSimulatorConfig config;
  config.laser_port = 0;
  const std::vector<std::uint8_t> four = config.drives.node_ids;
  config.drives.node_ids.pop_back();
  EXPECT_THROW(RobotSimulator(io, open_floor(), config), std::invalid_argument);
  config.drives.node_ids = four;
  config.inverted_nodes.push_back(9);  // not one of the drives
  EXPECT_THROW(RobotSimulator(io, open_floor(), config), std::invalid_argument);
  config.inverted_nodes.clear();
  config.step_period = 0ms;
  EXPECT_THROW(RobotSimulator(io, open_floor(), config), std::invalid_argument);
}

TEST(Plots, RefuseWhatCannotBeDrawn) {
  const auto scenario = open_floor();
  EXPECT_THROW(write_path_png(scenario, Trajectory{}, "/tmp/never.png"), std::invalid_argument);
  const std::vector<std::uint32_t> short_scan(100, 1000);
  EXPECT_THROW(write_scan_png(short_scan, scenario.robot, scenario.laser, "/tmp/never.png"),
               std::invalid_argument);
  relay::sim_world::World world(scenario);
  Trajectory one;
  one.record(world);
  EXPECT_THROW(write_path_png(scenario, one, "/nonexistent-dir/path.png"), std::runtime_error);
  EXPECT_THROW(write_scan_png(world.cast_scan(), scenario.robot, scenario.laser,
                              "/nonexistent-dir/scan.png"),
               std::runtime_error);
  EXPECT_THROW(write_summary_json(RunSummary{}, "/nonexistent-dir/summary.json"),
               std::runtime_error);
}

class PlotPixels : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() / ("sim_robot_plots_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(PlotPixels, ThePathRunsWhereTheRobotDroveAndEndsAtItsFinalPose) {
  auto scenario = open_floor();
  scenario.circles.push_back({{1.5, 1.2}, 0.2, {}});
  scenario.boxes.push_back({{1.0, -1.2, 0.3}, 0.6, 0.4, {}});
  relay::sim_world::World world(scenario);
  Trajectory trajectory;
  trajectory.record(world);
  for (int i = 0; i < 40; ++i) {
    world.step(0.1, {0.5, 0.1, 0.0});  // 2 m ahead, 0.4 m to the left
    trajectory.record(world);
  }
  const auto png = dir_ / "path.png";
  write_path_png(scenario, trajectory, png);
  EXPECT_GT(testing::expect_path_plot_shows(png, scenario, trajectory), 10);
  // Nothing is drawn where the robot never went and no obstacle stands.
  const cv::Mat image = testing::read_png(png);
  const PathPlotLayout layout = path_plot_layout(scenario, trajectory);
  EXPECT_TRUE(
      testing::colour_near(image, layout.axes(2.5, -1.5), relay::report::palette::kBackground, 0));
  EXPECT_FALSE(testing::colour_near(image, layout.axes(2.5, -1.5), kPathColour, 3));
}

TEST_F(PlotPixels, ScanPointsFallWhereTheRangesSayAndErrorCodesAreNotDrawn) {
  const auto scenario = open_floor();
  std::vector<std::uint32_t> ranges(relay::sim_world::LaserGeometry::kBeams, 1500);
  for (std::size_t i = 400; i <= 600; ++i) ranges[i] = 1;  // below the minimum: an error code
  for (std::size_t i = 700; i <= 800; ++i) ranges[i] = 2500 + static_cast<std::uint32_t>(i);
  const auto png = dir_ / "scan.png";
  write_scan_png(ranges, scenario.robot, scenario.laser, png);
  EXPECT_GT(testing::expect_scan_plot_shows(png, ranges, scenario.laser), 800);
  testing::expect_scan_thresholds_drawn(png, scenario.robot);
  // Where step 500 would have put a return at 1500 mm, there is none.
  const double a = relay::sim_world::LaserGeometry::angle_rad(500) + scenario.laser.mount.yaw_rad;
  const auto sensor = scenario.laser.mount.position();
  const cv::Point missing =
      scan_plot_axes()(sensor.x + 1.5 * std::cos(a), sensor.y + 1.5 * std::sin(a));
  EXPECT_FALSE(testing::colour_near(testing::read_png(png), missing, kReturnColour, 3));
}

// ---- The executable ----

using relay::test::Outcome;
using relay::test::slurp;

class RelaySimRobotCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sim_robot_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  Outcome run(const std::string& args) const {
    return relay::test::run_shell(std::string(RELAY_SIM_ROBOT_EXE) + " " + args, dir_);
  }
  std::string corridor() const {
    return (std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) / "corridor.json").string();
  }
  std::filesystem::path dir_;
};

TEST_F(RelaySimRobotCli, BadCommandLinesExitTwoWithOneLine) {
  const std::string pty = (dir_ / "slcan.link").string();
  const std::string base = "--scenario " + corridor() + " --pty " + pty + " --laser-port 0";
  std::ofstream(dir_ / "duplicate.json") << R"({"name": "a", "name": "b"})";
  std::ofstream(dir_ / "overflow.json") << R"({"robot": {"length_m": 1e400}})";
  for (const std::string& args :
       {std::string("--bogus"), std::string("--pty ") + pty,  // no scenario
        base + " --duration-s -1", base + " --duration-s abc", base + " --laser-port 70000",
        base + " --nodes 1,2,3", base + " --nodes 1,1,2,3", base + " --inverted-nodes 0",
        base + " --log-level loud",
        "--scenario " + (dir_ / "missing.json").string() + " --pty " + pty,
        // A directory or a bad scenario text, an inverted node the platform lacks, and the files
        // written at exit: each refused before the run.
        "--scenario " + dir_.string() + " --pty " + pty,
        "--scenario " + (dir_ / "duplicate.json").string() + " --pty " + pty,
        "--scenario " + (dir_ / "overflow.json").string() + " --pty " + pty,
        base + " --inverted-nodes 9", base + " --summary-json " + dir_.string(),
        base + " --path-png " + (dir_ / "no" / "path.png").string()}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.exit_code, 2) << args << "\n" << o.err;
    EXPECT_EQ(o.err.rfind("relay-sim-robot: error: ", 0), 0u) << args << "\n" << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << args << "\n" << o.err;
  }
}

TEST_F(RelaySimRobotCli, HelpExitsZero) {
  const Outcome o = run("--help");
  EXPECT_EQ(o.exit_code, 0);
  EXPECT_NE(o.out.find("--scenario"), std::string::npos);
  EXPECT_NE(o.out.find("--summary-json"), std::string::npos);
}

TEST_F(RelaySimRobotCli, ARunWritesItsPlotsAndSummary) {
  const auto path_png = dir_ / "path.png";
  const auto scan_png = dir_ / "scan.png";
  const auto summary = dir_ / "summary.json";
  const Outcome o =
      run("--scenario " + corridor() + " --pty " + (dir_ / "slcan.link").string() +
          " --laser-port 0 --duration-s 0.5 --path-png " + path_png.string() + " --scan-png " +
          scan_png.string() + " --summary-json " + summary.string() + " --log-level warn");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.out.find("min clearance"), std::string::npos) << o.out;
  // Nobody commands the drives: the path plot is the scenario's with the robot at its start (the
  // end marker there), the scan plot shows the laser on the platform and its returns.
  const auto scenario = relay::sim_world::load_scenario(corridor());
  relay::sim_world::World world(scenario);
  Trajectory at_start;
  at_start.record(world);
  testing::expect_path_plot_shows(path_png, scenario, at_start);
  const cv::Mat scan = testing::read_png(scan_png);
  ASSERT_FALSE(scan.empty());
  EXPECT_EQ(scan.cols, ScanPlotOptions{}.size_px);
  const auto sensor = scenario.laser.mount.position();
  EXPECT_TRUE(testing::colour_near(scan, scan_plot_axes()(sensor.x, sensor.y), kPlatformColour));
  cv::Mat returns;
  cv::inRange(scan, kReturnColour, kReturnColour, returns);
  EXPECT_GT(cv::countNonZero(returns), 100) << "the scan plot shows (almost) no returns";
  const auto json = nlohmann::json::parse(slurp(summary));
  EXPECT_EQ(json.at("scenario"), "corridor");
  EXPECT_EQ(json.at("collisions"), 0);
  // Nobody commands the drives: the robot stays at its start, clear of everything.
  EXPECT_GT(json.at("min_clearance_mm").get<double>(), 0.0);
  EXPECT_NEAR(json.at("distance_m").get<double>(), 0.0, 1e-9);
  EXPECT_GT(json.at("duration_s").get<double>(), 0.3);
}

}  // namespace
}  // namespace relay::sim_robot

// The whole avoidance loop in one process, faster than real time: the world, the laser
// simulator serving it over loopback TCP, the host's SCIP client, the corridor policy with turn
// hysteresis, inverse Mecanum kinematics to wheel speeds, a profile-velocity ramp per wheel
// (what the CiA 402 drives do with a target), forward kinematics back to a body twist, and the
// world stepping by it. The world measures the clearance: the independent witness.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "png_check.hpp"
#include "relay/decision/turn_hysteresis.hpp"
#include "relay/laser/scip_client.hpp"
#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_robot/path_plot.hpp"
#include "relay/sim_robot/scan_plot.hpp"
#include "relay/sim_robot/trajectory.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_robot {
namespace {

using namespace std::chrono_literals;

constexpr double kScanPeriodS = 0.025;   // simulated time per scan, the UST-10LX's 40 Hz
constexpr int kSubsteps = 5;             // world steps per scan
constexpr double kRampRpmPerS = 4000.0;  // the drives' default profile acceleration
constexpr double kSafetyDistanceM = 0.450;
constexpr double kGoalX = 7.5;  // past the shuttling box (x 2.5) and the pillar (x 5.5)
constexpr double kSimulatedLimitS = 120.0;

// One wheel's velocity following its target at the profile acceleration.
double ramp(double actual, double target, double dt_s) {
  const double step = kRampRpmPerS * dt_s;
  return actual + std::clamp(target - actual, -step, step);
}

struct LoopResult {
  bool reached_goal = false;
  std::uint64_t scans = 0;
  std::uint64_t protocol_errors = 0;
  double min_valid_range_mm = std::numeric_limits<double>::infinity();
  std::map<std::string, int> rules;
  std::vector<std::uint32_t> last_scan;
  Trajectory trajectory;
  int count(const std::string& rule) const {
    const auto it = rules.find(rule);
    return it == rules.end() ? 0 : it->second;
  }
};

LoopResult drive_through(relay::sim_world::World& world) {
  LoopResult result;
  boost::asio::io_context io;
  relay::sim_laser::LaserSimulatorOptions laser_options;
  laser_options.scan_period = 4ms;  // 25 ms of simulated time per scan: ~6x real time
  relay::sim_laser::LaserSimulator laser(io, world, 0, laser_options);

  relay::laser::ScipClientConfig client_config;
  client_config.address = "127.0.0.1";
  client_config.port = laser.port();
  relay::laser::ScipClient client(io, client_config);

  relay::decision::CorridorConfig corridor;
  corridor.side_margin_mm = 500.0;  // the safety distance beside the path, plus sensor noise
  corridor.back_mm = 600.0;         // room to stop: ramps and one scan of latency
  relay::decision::TurnHysteresisConfig hysteresis;
  hysteresis.evasion = relay::decision::TurnHysteresisConfig::Evasion::kStrafe;
  hysteresis.min_dwell_s = 2.0;
  relay::decision::TurnHysteresis policy({}, corridor, hysteresis);
  const relay::mecanum::MecanumKinematics kinematics;
  relay::mecanum::WheelSpeeds actual;
  result.trajectory.record(world);
  double next_record_s = 0.1;

  boost::asio::steady_timer wall_clock_guard(io);
  const auto finish = [&] {
    client.stop();
    laser.stop();
    wall_clock_guard.cancel();
  };
  client.start_streaming(
      [&](const relay::laser::LaserScan& scan) {
        ++result.scans;
        for (std::size_t i = 0; i < scan.size(); ++i) {
          if (scan.is_valid(i)) {
            result.min_valid_range_mm =
                std::min(result.min_valid_range_mm, static_cast<double>(scan.ranges_mm[i]));
          }
        }
        relay::decision::RangeScan view;
        view.angle_min_rad = scan.angle_min_rad;
        view.angle_increment_rad = scan.angle_increment_rad;
        view.ranges_mm = scan.ranges_mm;
        view.max_valid_mm = scan.max_range_mm;
        const relay::decision::Decision decision = policy.decide(view, world.time_s());
        ++result.rules[decision.explanation.rule];
        const auto twist = relay::mecanum::twist_for_mode(decision.mode, decision.speed_mps);
        const auto target = kinematics.inverse(twist.value_or(relay::Twist{}));
        const double dt = kScanPeriodS / kSubsteps;
        for (int k = 0; k < kSubsteps; ++k) {
          for (std::size_t m = 0; m < 4; ++m) {
            actual.motor_rpm[m] =
                ramp(actual.motor_rpm[m], target ? target->speeds.motor_rpm[m] : 0.0, dt);
          }
          world.step(dt, kinematics.forward(actual).value_or(relay::Twist{}));
        }
        if (world.time_s() >= next_record_s) {
          result.trajectory.record(world);
          next_record_s = world.time_s() + 0.1;
        }
        result.last_scan = scan.ranges_mm;
        result.reached_goal = world.robot_pose().x_m >= kGoalX;
        if (result.reached_goal || world.time_s() > kSimulatedLimitS) finish();
      },
      [&](const relay::laser::LaserError& error) {
        if (error.kind == relay::laser::LaserErrorKind::kProtocol) ++result.protocol_errors;
      });
  // Never hang a test run: a stalled loop ends here and fails the progress assertion.
  wall_clock_guard.expires_after(60s);
  wall_clock_guard.async_wait([&](const boost::system::error_code& ec) {
    if (!ec) finish();
  });
  io.run();
  result.trajectory.record(world);
  return result;
}

class ClosedLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(spdlog::level::warn);
    dir_ = std::filesystem::temp_directory_path() /
           ("sim_robot_closed_loop_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  // RELAY_TEST_KEEP_PNG=1 keeps the plots for a look.
  void TearDown() override {
    if (std::getenv("RELAY_TEST_KEEP_PNG") == nullptr) std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
};

TEST_F(ClosedLoopTest, DrivesThroughTheCorridorWithoutComingCloserThanTheSafetyDistance) {
  const auto scenario = relay::sim_world::load_scenario(
      std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) / "corridor.json");
  relay::sim_world::World world(scenario);
  const LoopResult run = drive_through(world);

  std::cout << "[ figures  ] " << world.time_s() << " s simulated, " << run.scans
            << " scans over TCP, x " << world.robot_pose().x_m << " m, path "
            << run.trajectory.distance_m() << " m, min clearance "
            << world.min_clearance_seen_m() * 1000.0 << " mm, min range " << run.min_valid_range_mm
            << " mm\n";
  ASSERT_GT(run.scans, 0u) << "no scan ever arrived over TCP";
  EXPECT_EQ(run.protocol_errors, 0u);
  EXPECT_TRUE(run.reached_goal) << "stuck at x = " << world.robot_pose().x_m << " after "
                                << world.time_s() << " s simulated";
  EXPECT_FALSE(world.collided_since_start());
  EXPECT_GE(world.min_clearance_seen_m(), kSafetyDistanceM)
      << "the world saw the footprint " << world.min_clearance_seen_m() * 1000.0
      << " mm from an obstacle";
  // The laser sits on the front edge, so no return can be nearer than the footprint's
  // clearance, except by the simulated sensor noise.
  EXPECT_GE(run.min_valid_range_mm, kSafetyDistanceM * 1000.0 - scenario.laser.noise_limit_mm);
  // It had to evade (the box enters the straight path, the pillar stands on it).
  EXPECT_GT(run.count("corridor.strafe_left") + run.count("corridor.strafe_right"), 0);

  const auto path_png = dir_ / "path.png";
  const auto scan_png = dir_ / "scan.png";
  write_path_png(scenario, run.trajectory, path_png);
  ASSERT_EQ(run.last_scan.size(), relay::sim_world::LaserGeometry::kBeams);
  write_scan_png(run.last_scan, scenario.robot, scenario.laser, scan_png);
  // The path where the run went, ending at its final pose, the obstacles where they are; the
  // scan's returns where its ranges put them.
  EXPECT_GT(testing::expect_path_plot_shows(path_png, scenario, run.trajectory), 50)
      << "too few path positions clear of the markers to look at";
  EXPECT_GT(testing::expect_scan_plot_shows(scan_png, run.last_scan, scenario.laser), 100)
      << "too few returns in view to look at";
  testing::expect_scan_thresholds_drawn(scan_png, scenario.robot);
}

}  // namespace
}  // namespace relay::sim_robot

#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/sim_drive/drive_simulator.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_robot/run_summary.hpp"
#include "relay/sim_robot/trajectory.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_robot {

struct RobotSimulatorConfig {
  std::uint16_t laser_port = 10940;  // 0 picks a free port
  relay::sim_laser::LaserSimulatorOptions laser;
  // Drives in motor order: node_ids[i] drives motor i + 1 (rear-left, rear-right, front-left,
  // front-right), the same convention as relay::canopen::DriveBusConfig.
  relay::sim_drive::DriveSimulatorConfig drives;
  // Drives mounted mirrored: their actual rpm is negated before kinematics, matching
  // DriveBusConfig::inverted_nodes on the master side.
  std::vector<std::uint8_t> inverted_nodes;
  relay::mecanum::MecanumParams mecanum;
  std::chrono::milliseconds step_period{10};  // world integration step
  double record_period_s = 0.1;               // trajectory snapshot interval
  // The paper's back-off distance; coming closer than this is logged as a warning.
  double safety_distance_m = 0.450;
};

// The robot in its world, closed through the wheels: one World, the laser simulator serving its
// scans over TCP and the simulated CiA 402 drives, all on the caller's io_context. Every
// step_period the drives' actual motor rpm go through forward Mecanum kinematics into a body
// twist, and World::step moves the platform by it, so whatever commands the drives (the real
// relay-lower over the SLCAN pty, a test's DriveBus) moves the scans too.
//
// The drives' frames are not routed anywhere here: attach drives() to a transport or put an
// SlcanPtyBridge in front of it.
class RobotSimulator {
 public:
  // Throws what its parts throw: std::invalid_argument for bad node ids or inverted nodes,
  // std::runtime_error when the laser port cannot be bound.
  RobotSimulator(boost::asio::io_context& io, relay::sim_world::Scenario scenario,
                 RobotSimulatorConfig config = {});
  ~RobotSimulator();
  RobotSimulator(const RobotSimulator&) = delete;
  RobotSimulator& operator=(const RobotSimulator&) = delete;

  // Powers the drives on and starts the world clock.
  void start();
  // Stops the clock, the drives and the laser server. Idempotent.
  void stop();

  relay::sim_world::World& world() { return world_; }
  const relay::sim_world::World& world() const { return world_; }
  relay::sim_drive::DriveSimulator& drives() { return drives_; }
  relay::sim_laser::LaserSimulator& laser() { return *laser_; }
  const Trajectory& trajectory() const { return trajectory_; }
  // The last scan the laser served (or, before any, one cast now from the current pose).
  std::vector<std::uint32_t> last_scan();
  // The body twist the wheels produced in the last step.
  const relay::Twist& last_twist() const { return last_twist_; }
  RunSummary summary() const;

  // One integration step of dt_s from the drives' current speeds (the timer calls it; public so
  // a test can step deterministically).
  void step(double dt_s);

 private:
  void schedule_step();

  boost::asio::io_context& io_;
  RobotSimulatorConfig config_;
  relay::sim_world::World world_;
  relay::mecanum::MecanumKinematics kinematics_;
  std::vector<double> direction_;  // +1 or -1 per drive, node_ids order
  relay::sim_drive::DriveSimulator drives_;
  std::unique_ptr<relay::sim_laser::LaserSimulator> laser_;
  std::optional<std::vector<std::uint32_t>> last_scan_;
  Trajectory trajectory_;
  boost::asio::steady_timer step_timer_;
  std::chrono::steady_clock::time_point last_step_{};
  double next_record_s_ = 0.0;
  double next_log_s_ = 0.0;
  bool in_collision_ = false;
  bool inside_safety_distance_ = false;
  std::uint64_t collisions_ = 0;
  relay::Twist last_twist_{};
  bool running_ = false;
};

}  // namespace relay::sim_robot

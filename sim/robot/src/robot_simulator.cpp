#include "relay/sim_robot/robot_simulator.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace relay::sim_robot {

namespace {

std::vector<double> directions(const std::vector<std::uint8_t>& node_ids,
                               const std::vector<std::uint8_t>& inverted) {
  if (node_ids.size() != 4) {
    throw std::invalid_argument("sim-robot: a Mecanum platform has 4 drives, got " +
                                std::to_string(node_ids.size()) + " node ids");
  }
  std::vector<double> direction(node_ids.size(), 1.0);
  for (const std::uint8_t node : inverted) {
    const auto it = std::find(node_ids.begin(), node_ids.end(), node);
    if (it == node_ids.end()) {
      throw std::invalid_argument("sim-robot: inverted node " + std::to_string(node) +
                                  " is not one of the simulated drives");
    }
    direction[static_cast<std::size_t>(it - node_ids.begin())] = -1.0;
  }
  return direction;
}

}  // namespace

RobotSimulator::RobotSimulator(boost::asio::io_context& io, relay::sim_world::Scenario scenario,
                               RobotSimulatorConfig config)
    : io_(io),
      config_(std::move(config)),
      world_(std::move(scenario)),
      kinematics_(config_.mecanum),
      direction_(directions(config_.drives.node_ids, config_.inverted_nodes)),
      drives_(io, config_.drives),
      step_timer_(io) {
  if (config_.step_period <= std::chrono::milliseconds::zero()) {
    throw std::invalid_argument("sim-robot: the step period must be positive");
  }
  laser_ =
      std::make_unique<relay::sim_laser::LaserSimulator>(io, relay::sim_laser::ScanSource([this] {
                                                           last_scan_ = world_.cast_scan();
                                                           return *last_scan_;
                                                         }),
                                                         config_.laser_port, config_.laser);
  next_record_s_ = world_.time_s();
  trajectory_.record(world_);
  in_collision_ = world_.robot_collides();
}

RobotSimulator::~RobotSimulator() {
  stop();
}

void RobotSimulator::start() {
  if (running_) return;
  running_ = true;
  drives_.start();
  last_step_ = std::chrono::steady_clock::now();
  schedule_step();
}

void RobotSimulator::stop() {
  if (laser_) laser_->stop();
  if (!running_) return;
  running_ = false;
  step_timer_.cancel();
  drives_.stop();
}

void RobotSimulator::schedule_step() {
  step_timer_.expires_at(last_step_ + config_.step_period);
  step_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    const auto now = std::chrono::steady_clock::now();
    step(std::chrono::duration<double>(now - last_step_).count());
    last_step_ = now;
    schedule_step();
  });
}

void RobotSimulator::step(double dt_s) {
  const std::vector<double> rpm = drives_.actual_rpm();
  relay::mecanum::WheelSpeeds speeds;
  for (std::size_t i = 0; i < speeds.motor_rpm.size() && i < rpm.size(); ++i) {
    speeds.motor_rpm[i] = rpm[i] * direction_[i];
  }
  // forward() refuses only non-finite speeds, which a drive never reports; standing still is
  // the safe reading if one ever did.
  last_twist_ = kinematics_.forward(speeds).value_or(relay::Twist{});
  const relay::sim_world::StepResult result = world_.step(dt_s, last_twist_);
  if (result.collision && !in_collision_) {
    ++collisions_;
    spdlog::warn("sim-robot: collision at t={:.2f} s, pose ({:.3f}, {:.3f}, {:.3f})",
                 world_.time_s(), result.robot_pose.x_m, result.robot_pose.y_m,
                 result.robot_pose.yaw_rad);
  }
  in_collision_ = result.collision;
  const bool inside = result.clearance_m < config_.safety_distance_m;
  if (inside && !inside_safety_distance_) {
    spdlog::warn(
        "sim-robot: t={:.2f} s, clearance {:.0f} mm is inside the {:.0f} mm safety distance",
        world_.time_s(), result.clearance_m * 1000.0, config_.safety_distance_m * 1000.0);
  } else if (!inside && inside_safety_distance_) {
    spdlog::info("sim-robot: t={:.2f} s, clear of the safety distance again (min so far {:.0f} mm)",
                 world_.time_s(), world_.min_clearance_seen_m() * 1000.0);
  }
  inside_safety_distance_ = inside;
  if (world_.time_s() + 1e-9 >= next_record_s_) {
    trajectory_.record(world_);
    next_record_s_ = world_.time_s() + config_.record_period_s;
  }
  if (world_.time_s() >= next_log_s_) {
    next_log_s_ = world_.time_s() + 1.0;
    spdlog::debug(
        "sim-robot: t={:.1f} s pose ({:.2f}, {:.2f}, {:.2f}) twist ({:.2f}, {:.2f}, {:.2f}) "
        "clearance {:.0f} mm, min {:.0f} mm",
        world_.time_s(), result.robot_pose.x_m, result.robot_pose.y_m, result.robot_pose.yaw_rad,
        last_twist_.vx_mps, last_twist_.vy_mps, last_twist_.wz_radps, result.clearance_m * 1000.0,
        world_.min_clearance_seen_m() * 1000.0);
  }
}

std::vector<std::uint32_t> RobotSimulator::last_scan() {
  if (!last_scan_) last_scan_ = world_.cast_scan();
  return *last_scan_;
}

RunSummary RobotSimulator::summary() const {
  RunSummary s;
  s.scenario = world_.scenario().name;
  s.duration_s = world_.time_s();
  // The last stretch since the final snapshot counts too.
  s.distance_m = trajectory_.distance_m();
  if (!trajectory_.empty()) {
    s.distance_m += relay::sim_world::norm(world_.robot_pose().position() -
                                           trajectory_.samples().back().robot.position());
  }
  s.min_clearance_mm = world_.min_clearance_seen_m() * 1000.0;
  s.collisions = collisions_;
  s.final_pose = world_.robot_pose();
  s.scans_served = laser_ ? laser_->scans_sent() : 0;
  return s;
}

}  // namespace relay::sim_robot

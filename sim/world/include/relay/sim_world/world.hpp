#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <random>
#include <vector>

#include "relay/command.hpp"
#include "relay/sim_world/geometry.hpp"
#include "relay/sim_world/scenario.hpp"

namespace relay::sim_world {

// The UST-10LX scan geometry the ray caster reproduces: steps 0..1080 at 1440 steps per turn,
// step 540 straight ahead, so 1081 beams over 270 degrees, 0.25 degrees apart.
struct LaserGeometry {
  static constexpr int kFirstStep = 0;
  static constexpr int kLastStep = 1080;
  static constexpr int kFrontStep = 540;
  static constexpr int kStepsPerTurn = 1440;
  static constexpr std::size_t kBeams = kLastStep - kFirstStep + 1;
  // REP-103 angle in the laser frame: 0 ahead, positive to the left (counter-clockwise).
  static double angle_rad(int step);
};

struct StepResult {
  Pose2D robot_pose;
  bool collision = false;    // footprint overlaps an obstacle after the step
  double clearance_m = 0.0;  // footprint to nearest obstacle after the step
};

// A 2D world: static walls, boxes and circles that may move along their scripted motion, and a
// rectangular robot carrying the laser. Time only moves when advance_time()/step() are called,
// so a test or a co-simulation decides the clock.
class World {
 public:
  explicit World(Scenario scenario);
  static World load(const std::filesystem::path& scenario_file);

  const Scenario& scenario() const { return scenario_; }
  double time_s() const { return time_s_; }

  const Pose2D& robot_pose() const { return robot_pose_; }
  void set_robot_pose(const Pose2D& pose);
  Pose2D laser_pose() const { return robot_pose_.compose(scenario_.laser.mount); }

  // Moves obstacles; the robot stays where it is.
  void advance_time(double dt_s);
  // Integrates the body twist (REP-103 base frame) over dt, moves obstacles, checks collision.
  // The drive simulator's wheel speeds enter here through forward Mecanum kinematics.
  StepResult step(double dt_s, const relay::Twist& body_twist);

  // All 1081 beams, steps 0..1080, in mm. Beams that hit nothing within range, or closer than
  // the minimum range, carry the scenario's no-return code. Noise (if configured) is drawn from
  // the world's seeded generator, so a given seed replays the same scans. The robot's own body
  // is not an obstacle to its laser: a simplification, the beams behind the front edge would
  // graze the platform sides on the real mounting.
  std::vector<std::uint32_t> cast_scan();
  // Noise-free distance along one beam in the laser frame, metres; nullopt when nothing is hit.
  std::optional<double> cast_ray_m(double angle_in_laser_frame_rad) const;

  bool robot_collides() const;
  double robot_clearance_m() const;
  double min_clearance_seen_m() const { return min_clearance_seen_m_; }
  bool collided_since_start() const { return collided_; }

  // Current obstacle poses (after motion).
  Pose2D box_pose(std::size_t index) const;
  Vec2 circle_center(std::size_t index) const;
  std::vector<Vec2> robot_footprint() const;

 private:
  void update_clearance();

  Scenario scenario_;
  double time_s_ = 0.0;
  Pose2D robot_pose_;
  std::vector<Pose2D> box_poses_;
  std::vector<Vec2> circle_centers_;
  std::mt19937 rng_;
  double min_clearance_seen_m_;
  bool collided_ = false;
};

// Position along a scripted motion `t_s` seconds after the start at `start`.
Vec2 position_on_motion(const Motion& motion, Vec2 start, double t_s);

}  // namespace relay::sim_world

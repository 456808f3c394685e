#include "relay/sim_world/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace relay::sim_world {

double LaserGeometry::angle_rad(int step) {
  return (step - kFrontStep) * 2.0 * std::numbers::pi / kStepsPerTurn;
}

Vec2 position_on_motion(const Motion& motion, Vec2 start, double t_s) {
  if (motion.kind == Motion::Kind::kStatic || motion.speed_mps <= 0.0 || t_s <= 0.0) {
    return start;
  }
  std::vector<Vec2> path{start};
  path.insert(path.end(), motion.points_m.begin(), motion.points_m.end());
  bool cyclic = true;
  if (motion.kind == Motion::Kind::kBackAndForth) {
    path.push_back(start);
  } else if (motion.loop) {
    path.push_back(start);
  } else {
    cyclic = false;
  }
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += norm(path[i] - path[i - 1]);
  if (length <= 0.0) return start;
  double s = motion.speed_mps * t_s;
  s = cyclic ? std::fmod(s, length) : std::min(s, length);
  for (std::size_t i = 1; i < path.size(); ++i) {
    const double segment = norm(path[i] - path[i - 1]);
    if (s <= segment && segment > 0.0) return path[i - 1] + (path[i] - path[i - 1]) * (s / segment);
    s -= segment;
  }
  return path.back();
}

World::World(Scenario scenario)
    : scenario_(std::move(scenario)),
      robot_pose_(scenario_.robot.start),
      rng_(scenario_.laser.seed),
      min_clearance_seen_m_(std::numeric_limits<double>::infinity()) {
  advance_time(0.0);
}

World World::load(const std::filesystem::path& scenario_file) {
  return World(load_scenario(scenario_file));
}

void World::set_robot_pose(const Pose2D& pose) {
  robot_pose_ = pose;
  update_clearance();
}

void World::advance_time(double dt_s) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("World::advance_time: dt_s must be finite and >= 0");
  }
  time_s_ += dt_s;
  box_poses_.clear();
  for (const Box& box : scenario_.boxes) {
    const Vec2 p = position_on_motion(box.motion, box.pose.position(), time_s_);
    box_poses_.push_back({p.x, p.y, box.pose.yaw_rad});
  }
  circle_centers_.clear();
  for (const Circle& circle : scenario_.circles) {
    circle_centers_.push_back(position_on_motion(circle.motion, circle.center_m, time_s_));
  }
  update_clearance();
}

StepResult World::step(double dt_s, const relay::Twist& body_twist) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("World::step: dt_s must be finite and >= 0");
  }
  // Midpoint heading keeps a pure rotation plus translation on its arc to second order.
  const double mid_yaw = robot_pose_.yaw_rad + body_twist.wz_radps * dt_s / 2.0;
  const Vec2 velocity = rotate({body_twist.vx_mps, body_twist.vy_mps}, mid_yaw);
  robot_pose_.x_m += velocity.x * dt_s;
  robot_pose_.y_m += velocity.y * dt_s;
  robot_pose_.yaw_rad =
      std::remainder(robot_pose_.yaw_rad + body_twist.wz_radps * dt_s, 2.0 * std::numbers::pi);
  advance_time(dt_s);
  return StepResult{robot_pose_, robot_collides(), robot_clearance_m()};
}

std::optional<double> World::cast_ray_m(double angle_in_laser_frame_rad) const {
  const Pose2D laser = laser_pose();
  const Vec2 origin = laser.position();
  const double yaw = laser.yaw_rad + angle_in_laser_frame_rad;
  const Vec2 direction{std::cos(yaw), std::sin(yaw)};
  std::optional<double> best;
  auto consider = [&](std::optional<double> t) {
    if (t && (!best || *t < *best)) best = t;
  };
  for (const Wall& wall : scenario_.walls) {
    consider(ray_segment(origin, direction, wall.from_m, wall.to_m));
  }
  for (std::size_t i = 0; i < box_poses_.size(); ++i) {
    const auto corners =
        rectangle_corners(box_poses_[i], scenario_.boxes[i].length_m, scenario_.boxes[i].width_m);
    for (std::size_t k = 0; k < corners.size(); ++k) {
      consider(ray_segment(origin, direction, corners[k], corners[(k + 1) % corners.size()]));
    }
  }
  for (std::size_t i = 0; i < circle_centers_.size(); ++i) {
    consider(ray_circle(origin, direction, circle_centers_[i], scenario_.circles[i].radius_m));
  }
  return best;
}

std::vector<std::uint32_t> World::cast_scan() {
  const LaserSpec& spec = scenario_.laser;
  std::normal_distribution<double> noise(0.0,
                                         spec.noise_stddev_mm > 0 ? spec.noise_stddev_mm : 1.0);
  std::vector<std::uint32_t> ranges(LaserGeometry::kBeams, spec.no_return_code);
  for (int step = LaserGeometry::kFirstStep; step <= LaserGeometry::kLastStep; ++step) {
    const auto hit = cast_ray_m(LaserGeometry::angle_rad(step));
    if (!hit) continue;
    double range_mm = *hit * 1000.0;
    if (spec.noise_stddev_mm > 0.0) {
      range_mm += std::clamp(noise(rng_), -spec.noise_limit_mm, spec.noise_limit_mm);
    }
    const double rounded = std::round(range_mm);
    if (rounded < spec.min_range_mm || rounded > spec.max_range_mm) continue;
    ranges[static_cast<std::size_t>(step - LaserGeometry::kFirstStep)] =
        static_cast<std::uint32_t>(rounded);
  }
  return ranges;
}

std::vector<Vec2> World::robot_footprint() const {
  return rectangle_corners(robot_pose_, scenario_.robot.length_m, scenario_.robot.width_m);
}

double World::robot_clearance_m() const {
  const auto footprint = robot_footprint();
  double best = std::numeric_limits<double>::infinity();
  for (const Wall& wall : scenario_.walls) {
    const Vec2 segment[] = {wall.from_m, wall.to_m};
    best = std::min(best, polygon_polygon_distance(footprint, segment));
  }
  for (std::size_t i = 0; i < box_poses_.size(); ++i) {
    const auto corners =
        rectangle_corners(box_poses_[i], scenario_.boxes[i].length_m, scenario_.boxes[i].width_m);
    best = std::min(best, polygon_polygon_distance(footprint, corners));
  }
  for (std::size_t i = 0; i < circle_centers_.size(); ++i) {
    best = std::min(best, polygon_circle_distance(footprint, circle_centers_[i],
                                                  scenario_.circles[i].radius_m));
  }
  return best;
}

bool World::robot_collides() const {
  return robot_clearance_m() <= 0.0;
}

void World::update_clearance() {
  const double clearance = robot_clearance_m();
  min_clearance_seen_m_ = std::min(min_clearance_seen_m_, clearance);
  if (clearance <= 0.0) collided_ = true;
}

Pose2D World::box_pose(std::size_t index) const {
  return box_poses_.at(index);
}
Vec2 World::circle_center(std::size_t index) const {
  return circle_centers_.at(index);
}

}  // namespace relay::sim_world

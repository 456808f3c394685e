#pragma once

#include <cstddef>
#include <vector>

#include "relay/sim_world/world.hpp"

namespace relay::sim_robot {

// The world as it was at one instant: where the robot and every obstacle stood.
struct TrajectorySample {
  double time_s = 0.0;
  relay::sim_world::Pose2D robot;
  std::vector<relay::sim_world::Pose2D> boxes;
  std::vector<relay::sim_world::Vec2> circles;
  double clearance_m = 0.0;
  bool collision = false;
};

// Snapshots of a run, for the path plot and the summary.
class Trajectory {
 public:
  void record(const relay::sim_world::World& world);
  const std::vector<TrajectorySample>& samples() const { return samples_; }
  bool empty() const { return samples_.empty(); }
  // Length of the polyline through the recorded robot positions.
  double distance_m() const { return distance_m_; }

 private:
  std::vector<TrajectorySample> samples_;
  double distance_m_ = 0.0;
};

}  // namespace relay::sim_robot

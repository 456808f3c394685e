#include "relay/sim_robot/trajectory.hpp"

namespace relay::sim_robot {

void Trajectory::record(const relay::sim_world::World& world) {
  TrajectorySample sample;
  sample.time_s = world.time_s();
  sample.robot = world.robot_pose();
  const auto& scenario = world.scenario();
  sample.boxes.reserve(scenario.boxes.size());
  for (std::size_t i = 0; i < scenario.boxes.size(); ++i) sample.boxes.push_back(world.box_pose(i));
  sample.circles.reserve(scenario.circles.size());
  for (std::size_t i = 0; i < scenario.circles.size(); ++i) {
    sample.circles.push_back(world.circle_center(i));
  }
  sample.clearance_m = world.robot_clearance_m();
  sample.collision = world.robot_collides();
  if (!samples_.empty()) {
    distance_m_ +=
        relay::sim_world::norm(sample.robot.position() - samples_.back().robot.position());
  }
  samples_.push_back(std::move(sample));
}

}  // namespace relay::sim_robot

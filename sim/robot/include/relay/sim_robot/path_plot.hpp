#pragma once

#include <filesystem>

#include "relay/sim_robot/trajectory.hpp"
#include "relay/sim_world/scenario.hpp"

namespace relay::sim_robot {

struct PathPlotOptions {
  int width_px = 1400;  // the height follows from the scene's aspect ratio
  double margin_m = 0.5;
  double footprint_every_s = 4.0;  // robot outline drawn at this interval
};

// Top view of a run: walls, boxes and circles (moving ones at every recorded position, faint,
// and solid where they ended), the robot's path with its footprint at intervals, start and end
// marked, a 1 m scale bar. Throws std::runtime_error naming the file when it cannot be written,
// std::invalid_argument for an empty trajectory.
void write_path_png(const relay::sim_world::Scenario& scenario, const Trajectory& trajectory,
                    const std::filesystem::path& file, const PathPlotOptions& options = {});

}  // namespace relay::sim_robot

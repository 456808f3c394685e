#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "relay/report/plot_canvas.hpp"
#include "relay/sim_robot/trajectory.hpp"
#include "relay/sim_world/scenario.hpp"

namespace relay::sim_robot {

struct PathPlotOptions {
  int width_px = 1400;  // the height follows from the scene's aspect ratio
  double margin_m = 0.5;
  double footprint_every_s = 4.0;  // robot outline drawn at this interval
};

// Where write_path_png draws a run: the image size and the world-to-pixel mapping fitted to
// everything the run touched plus the margin. Throws std::invalid_argument for an empty
// trajectory or a width below 200 px.
struct PathPlotLayout {
  cv::Size size_px;
  relay::report::WorldToPixel axes;
};
PathPlotLayout path_plot_layout(const relay::sim_world::Scenario& scenario,
                                const Trajectory& trajectory, const PathPlotOptions& options = {});

// The colours of the path plot's layers (from relay::report's palette).
inline const cv::Scalar& kPathColour = relay::report::palette::kAccent;
inline const cv::Scalar& kObstacleColour = relay::report::palette::kSolid;  // walls, final poses
inline const cv::Scalar& kStartColour = relay::report::palette::kGo;
inline const cv::Scalar& kEndColour = relay::report::palette::kMark;  // and footprints in contact

// Top view of a run: walls, boxes and circles (moving ones at every recorded position, faint,
// and solid where they ended), the robot's path with its footprint at intervals, start and end
// marked, a 1 m scale bar. Throws std::runtime_error naming the file when it cannot be written,
// std::invalid_argument for an empty trajectory.
void write_path_png(const relay::sim_world::Scenario& scenario, const Trajectory& trajectory,
                    const std::filesystem::path& file, const PathPlotOptions& options = {});

}  // namespace relay::sim_robot

#include "relay/sim_robot/path_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace relay::sim_robot {

namespace {

using relay::report::PlotCanvas;
using relay::sim_world::Pose2D;
using relay::sim_world::Vec2;
namespace palette = relay::report::palette;

cv::Point2d pt(Vec2 p) {
  return {p.x, p.y};
}

std::vector<cv::Point2d> pts(const std::vector<Vec2>& corners) {
  std::vector<cv::Point2d> out;
  out.reserve(corners.size());
  for (const Vec2& c : corners) out.push_back(pt(c));
  return out;
}

struct Bounds {
  double min_x = std::numeric_limits<double>::infinity();
  double min_y = std::numeric_limits<double>::infinity();
  double max_x = -std::numeric_limits<double>::infinity();
  double max_y = -std::numeric_limits<double>::infinity();
  void add(Vec2 p, double pad = 0.0) {
    min_x = std::min(min_x, p.x - pad);
    min_y = std::min(min_y, p.y - pad);
    max_x = std::max(max_x, p.x + pad);
    max_y = std::max(max_y, p.y + pad);
  }
};

Bounds scene_bounds(const relay::sim_world::Scenario& scenario, const Trajectory& trajectory) {
  Bounds b;
  for (const auto& wall : scenario.walls) {
    b.add(wall.from_m);
    b.add(wall.to_m);
  }
  const double robot_reach = std::hypot(scenario.robot.length_m, scenario.robot.width_m) / 2.0;
  for (const auto& sample : trajectory.samples()) {
    b.add(sample.robot.position(), robot_reach);
    for (std::size_t i = 0; i < sample.boxes.size(); ++i) {
      const auto& box = scenario.boxes[i];
      b.add(sample.boxes[i].position(), std::hypot(box.length_m, box.width_m) / 2.0);
    }
    for (std::size_t i = 0; i < sample.circles.size(); ++i) {
      b.add(sample.circles[i], scenario.circles[i].radius_m);
    }
  }
  return b;
}

}  // namespace

PathPlotLayout path_plot_layout(const relay::sim_world::Scenario& scenario,
                                const Trajectory& trajectory, const PathPlotOptions& options) {
  if (trajectory.empty()) throw std::invalid_argument("path plot: the trajectory is empty");
  if (options.width_px < 200) throw std::invalid_argument("path plot: width_px below 200");
  Bounds bounds = scene_bounds(scenario, trajectory);
  bounds.add({bounds.min_x, bounds.min_y}, options.margin_m);
  bounds.add({bounds.max_x, bounds.max_y}, options.margin_m);
  const double width_m = bounds.max_x - bounds.min_x;
  const double height_m = bounds.max_y - bounds.min_y;
  const double px_per_m = options.width_px / width_m;
  const int height_px =
      std::clamp(static_cast<int>(std::lround(height_m * px_per_m)), 100, 4 * options.width_px);
  return {{options.width_px, height_px},
          relay::report::WorldToPixel::x_right_y_up(bounds.min_x, bounds.max_y, px_per_m)};
}

void write_path_png(const relay::sim_world::Scenario& scenario, const Trajectory& trajectory,
                    const std::filesystem::path& file, const PathPlotOptions& options) {
  if (trajectory.empty()) {
    throw std::invalid_argument("path plot " + file.string() + ": the trajectory is empty");
  }
  const PathPlotLayout layout = path_plot_layout(scenario, trajectory, options);
  PlotCanvas canvas(layout.size_px, layout.axes);
  const double length_m = scenario.robot.length_m;
  const double width_m = scenario.robot.width_m;

  const auto& samples = trajectory.samples();
  // Swept positions of the moving obstacles first, so everything else is drawn over them.
  for (std::size_t i = 0; i < scenario.boxes.size(); ++i) {
    if (scenario.boxes[i].motion.kind == relay::sim_world::Motion::Kind::kStatic) continue;
    for (const auto& sample : samples) {
      canvas.polygon(pts(relay::sim_world::rectangle_corners(
                         sample.boxes[i], scenario.boxes[i].length_m, scenario.boxes[i].width_m)),
                     palette::kFaint, true);
    }
  }
  for (std::size_t i = 0; i < scenario.circles.size(); ++i) {
    if (scenario.circles[i].motion.kind == relay::sim_world::Motion::Kind::kStatic) continue;
    for (const auto& sample : samples) {
      canvas.circle(pt(sample.circles[i]), scenario.circles[i].radius_m, palette::kFaint,
                    cv::FILLED);
    }
  }

  // Robot footprint at intervals, then the path of its centre.
  double next_footprint_s = samples.front().time_s;
  for (const auto& sample : samples) {
    if (sample.time_s + 1e-9 < next_footprint_s) continue;
    next_footprint_s = sample.time_s + options.footprint_every_s;
    canvas.polygon(pts(relay::sim_world::rectangle_corners(sample.robot, length_m, width_m)),
                   sample.collision ? kEndColour : palette::kAccentLight, false, 1);
  }
  std::vector<cv::Point> path;
  path.reserve(samples.size());
  for (const auto& sample : samples) path.push_back(canvas.to_px(pt(sample.robot.position())));
  cv::polylines(canvas.image(), path, false, kPathColour, 2, cv::LINE_AA);

  // Obstacles where they are at the end of the run.
  for (const auto& wall : scenario.walls) {
    canvas.line(pt(wall.from_m), pt(wall.to_m), kObstacleColour, 3);
  }
  const auto& last = samples.back();
  for (std::size_t i = 0; i < scenario.boxes.size(); ++i) {
    canvas.polygon(pts(relay::sim_world::rectangle_corners(
                       last.boxes[i], scenario.boxes[i].length_m, scenario.boxes[i].width_m)),
                   kObstacleColour, true);
  }
  for (std::size_t i = 0; i < scenario.circles.size(); ++i) {
    canvas.circle(pt(last.circles[i]), scenario.circles[i].radius_m, kObstacleColour, cv::FILLED);
  }

  // Start and end, drawn with their heading.
  const auto mark = [&](const Pose2D& pose, const cv::Scalar& colour, const char* label,
                        cv::Point label_offset) {
    canvas.polygon(pts(relay::sim_world::rectangle_corners(pose, length_m, width_m)), colour, false,
                   2);
    const Vec2 nose = pose.transform({length_m / 2.0, 0.0});
    cv::arrowedLine(canvas.image(), canvas.to_px(pt(pose.position())), canvas.to_px(pt(nose)),
                    colour, 2, cv::LINE_AA, 0, 0.3);
    canvas.text(label, canvas.to_px(pt(pose.position())) + label_offset, 0.5, colour);
  };
  // Labels on opposite sides, so a run that ends where it began stays readable.
  mark(samples.front().robot, kStartColour, "start", {-20, 30});
  mark(last.robot, kEndColour, "end", {-12, -22});

  // 1 m scale bar in the bottom-left corner.
  cv::Mat& image = canvas.image();
  const int bar_px = static_cast<int>(std::lround(layout.axes.px_per_m()));
  const cv::Point bar_left(15, layout.size_px.height - 15);
  cv::line(image, bar_left, bar_left + cv::Point(bar_px, 0), palette::kInk, 3);
  cv::line(image, bar_left + cv::Point(0, -5), bar_left + cv::Point(0, 5), palette::kInk, 2);
  cv::line(image, bar_left + cv::Point(bar_px, -5), bar_left + cv::Point(bar_px, 5), palette::kInk,
           2);
  canvas.text("1 m", bar_left + cv::Point(bar_px / 2 - 12, -10));
  canvas.text(scenario.name.empty() ? std::string("scenario") : scenario.name, {15, 25}, 0.6);

  canvas.save(file, "path plot");
}

}  // namespace relay::sim_robot

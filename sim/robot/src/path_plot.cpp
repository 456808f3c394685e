#include "relay/sim_robot/path_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace relay::sim_robot {

namespace {

using relay::sim_world::Pose2D;
using relay::sim_world::Vec2;

const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kObstacle(60, 60, 60);
const cv::Scalar kSwept(225, 215, 205);
const cv::Scalar kPath(200, 90, 20);
const cv::Scalar kFootprint(230, 170, 120);
const cv::Scalar kStart(40, 160, 40);
const cv::Scalar kEnd(30, 30, 210);
const cv::Scalar kText(20, 20, 20);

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

// World metres to image pixels: x to the right, y up.
struct Canvas {
  Bounds bounds;
  double px_per_m = 1.0;
  cv::Mat image;

  cv::Point to_px(Vec2 p) const {
    return {static_cast<int>(std::lround((p.x - bounds.min_x) * px_per_m)),
            static_cast<int>(std::lround((bounds.max_y - p.y) * px_per_m))};
  }
  void polygon(const std::vector<Vec2>& corners, const cv::Scalar& color, bool filled,
               int thickness = 1) {
    std::vector<cv::Point> points;
    points.reserve(corners.size());
    for (const Vec2& c : corners) points.push_back(to_px(c));
    if (filled) {
      cv::fillConvexPoly(image, points, color, cv::LINE_AA);
    } else {
      cv::polylines(image, points, true, color, thickness, cv::LINE_AA);
    }
  }
  void circle(Vec2 center, double radius_m, const cv::Scalar& color, int thickness) {
    cv::circle(image, to_px(center),
               std::max(1, static_cast<int>(std::lround(radius_m * px_per_m))), color, thickness,
               cv::LINE_AA);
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

void write_path_png(const relay::sim_world::Scenario& scenario, const Trajectory& trajectory,
                    const std::filesystem::path& file, const PathPlotOptions& options) {
  if (trajectory.empty()) {
    throw std::invalid_argument("path plot " + file.string() + ": the trajectory is empty");
  }
  if (options.width_px < 200) throw std::invalid_argument("path plot: width_px below 200");
  Canvas canvas;
  canvas.bounds = scene_bounds(scenario, trajectory);
  canvas.bounds.add({canvas.bounds.min_x, canvas.bounds.min_y}, options.margin_m);
  canvas.bounds.add({canvas.bounds.max_x, canvas.bounds.max_y}, options.margin_m);
  const double width_m = canvas.bounds.max_x - canvas.bounds.min_x;
  const double height_m = canvas.bounds.max_y - canvas.bounds.min_y;
  canvas.px_per_m = options.width_px / width_m;
  const int height_px = std::clamp(static_cast<int>(std::lround(height_m * canvas.px_per_m)), 100,
                                   4 * options.width_px);
  canvas.image = cv::Mat(height_px, options.width_px, CV_8UC3, kBackground);

  const auto& samples = trajectory.samples();
  // Swept positions of the moving obstacles first, so everything else is drawn over them.
  for (std::size_t i = 0; i < scenario.boxes.size(); ++i) {
    if (scenario.boxes[i].motion.kind == relay::sim_world::Motion::Kind::kStatic) continue;
    for (const auto& sample : samples) {
      canvas.polygon(relay::sim_world::rectangle_corners(
                         sample.boxes[i], scenario.boxes[i].length_m, scenario.boxes[i].width_m),
                     kSwept, true);
    }
  }
  for (std::size_t i = 0; i < scenario.circles.size(); ++i) {
    if (scenario.circles[i].motion.kind == relay::sim_world::Motion::Kind::kStatic) continue;
    for (const auto& sample : samples) {
      canvas.circle(sample.circles[i], scenario.circles[i].radius_m, kSwept, cv::FILLED);
    }
  }

  // Robot footprint at intervals, then the path of its centre.
  double next_footprint_s = samples.front().time_s;
  for (const auto& sample : samples) {
    if (sample.time_s + 1e-9 < next_footprint_s) continue;
    next_footprint_s = sample.time_s + options.footprint_every_s;
    canvas.polygon(relay::sim_world::rectangle_corners(sample.robot, scenario.robot.length_m,
                                                       scenario.robot.width_m),
                   sample.collision ? kEnd : kFootprint, false, 1);
  }
  std::vector<cv::Point> path;
  path.reserve(samples.size());
  for (const auto& sample : samples) path.push_back(canvas.to_px(sample.robot.position()));
  cv::polylines(canvas.image, path, false, kPath, 2, cv::LINE_AA);

  // Obstacles where they are at the end of the run.
  for (const auto& wall : scenario.walls) {
    cv::line(canvas.image, canvas.to_px(wall.from_m), canvas.to_px(wall.to_m), kObstacle, 3,
             cv::LINE_AA);
  }
  const auto& last = samples.back();
  for (std::size_t i = 0; i < scenario.boxes.size(); ++i) {
    canvas.polygon(relay::sim_world::rectangle_corners(last.boxes[i], scenario.boxes[i].length_m,
                                                       scenario.boxes[i].width_m),
                   kObstacle, true);
  }
  for (std::size_t i = 0; i < scenario.circles.size(); ++i) {
    canvas.circle(last.circles[i], scenario.circles[i].radius_m, kObstacle, cv::FILLED);
  }

  // Start and end, drawn with their heading.
  const auto mark = [&](const Pose2D& pose, const cv::Scalar& color, const char* label,
                        cv::Point label_offset) {
    canvas.polygon(
        relay::sim_world::rectangle_corners(pose, scenario.robot.length_m, scenario.robot.width_m),
        color, false, 2);
    const Vec2 nose = pose.transform({scenario.robot.length_m / 2.0, 0.0});
    cv::arrowedLine(canvas.image, canvas.to_px(pose.position()), canvas.to_px(nose), color, 2,
                    cv::LINE_AA, 0, 0.3);
    cv::putText(canvas.image, label, canvas.to_px(pose.position()) + label_offset,
                cv::FONT_HERSHEY_SIMPLEX, 0.5, color, 1, cv::LINE_AA);
  };
  // Labels on opposite sides, so a run that ends where it began stays readable.
  mark(samples.front().robot, kStart, "start", {-20, 30});
  mark(last.robot, kEnd, "end", {-12, -22});

  // 1 m scale bar in the bottom-left corner.
  const int bar_px = static_cast<int>(std::lround(canvas.px_per_m));
  const cv::Point bar_left(15, height_px - 15);
  cv::line(canvas.image, bar_left, bar_left + cv::Point(bar_px, 0), kText, 3);
  cv::line(canvas.image, bar_left + cv::Point(0, -5), bar_left + cv::Point(0, 5), kText, 2);
  cv::line(canvas.image, bar_left + cv::Point(bar_px, -5), bar_left + cv::Point(bar_px, 5), kText,
           2);
  cv::putText(canvas.image, "1 m", bar_left + cv::Point(bar_px / 2 - 12, -10),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, kText, 1, cv::LINE_AA);
  cv::putText(canvas.image, scenario.name.empty() ? std::string("scenario") : scenario.name,
              {15, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, kText, 1, cv::LINE_AA);

  bool written = false;
  try {
    written = cv::imwrite(file.string(), canvas.image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write the path plot " + file.string() + ": " + e.what());
  }
  if (!written) throw std::runtime_error("cannot write the path plot " + file.string());
}

}  // namespace relay::sim_robot

#pragma once

// Checks that a path or scan plot shows what it must, where it must: the plot code exposes its
// world-to-pixel mapping (path_plot_layout, scan_plot_axes) and its layer colours, and these
// helpers look up the pixels where the run's poses, the scenario's obstacles and the scan's
// returns fall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <span>
#include <string>

#include "relay/sim_robot/path_plot.hpp"
#include "relay/sim_robot/scan_plot.hpp"
#include "relay/sim_world/geometry.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_robot::testing {

inline cv::Mat read_png(const std::filesystem::path& file) {
  return cv::imread(file.string(), cv::IMREAD_COLOR);
}

// Whether a pixel within `radius` of `px` has exactly `colour` (the anti-aliased edges of a
// shape blend; its inside does not, and rounding may put the inside one pixel off).
inline bool colour_near(const cv::Mat& image, cv::Point px, const cv::Scalar& colour,
                        int radius = 1) {
  const cv::Vec3b want(static_cast<std::uint8_t>(colour[0]), static_cast<std::uint8_t>(colour[1]),
                       static_cast<std::uint8_t>(colour[2]));
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const cv::Point p = px + cv::Point(dx, dy);
      if (p.x < 0 || p.y < 0 || p.x >= image.cols || p.y >= image.rows) continue;
      if (image.at<cv::Vec3b>(p) == want) return true;
    }
  }
  return false;
}

// The walls and the obstacles where the run ended are drawn in the obstacle colour at their
// mapped positions (walls at a quarter, half and three quarters of their length).
inline void expect_obstacles_drawn(const cv::Mat& image, const relay::report::WorldToPixel& axes,
                                   const relay::sim_world::Scenario& scenario,
                                   const TrajectorySample& last) {
  for (const auto& wall : scenario.walls) {
    for (const double t : {0.25, 0.5, 0.75}) {
      const relay::sim_world::Vec2 p = wall.from_m + (wall.to_m - wall.from_m) * t;
      EXPECT_TRUE(colour_near(image, axes(p.x, p.y), kObstacleColour))
          << "no wall drawn at (" << p.x << ", " << p.y << ") m";
    }
  }
  for (const auto& box : last.boxes) {
    EXPECT_TRUE(colour_near(image, axes(box.x_m, box.y_m), kObstacleColour))
        << "no box drawn at (" << box.x_m << ", " << box.y_m << ") m";
  }
  for (const auto& circle : last.circles) {
    EXPECT_TRUE(colour_near(image, axes(circle.x, circle.y), kObstacleColour))
        << "no circle drawn at (" << circle.x << ", " << circle.y << ") m";
  }
}

// The path plot of `trajectory`: its size, the end marker where the run ended, the start marker
// where it began, the path's colour at every recorded position clear of the markers and of the
// obstacles' final places, and the obstacles. Returns how many path positions it checked.
inline int expect_path_plot_shows(const std::filesystem::path& file,
                                  const relay::sim_world::Scenario& scenario,
                                  const Trajectory& trajectory,
                                  const PathPlotOptions& options = {}) {
  const cv::Mat image = read_png(file);
  if (image.empty()) {
    ADD_FAILURE() << file << " is not a readable PNG";
    return 0;
  }
  const PathPlotLayout layout = path_plot_layout(scenario, trajectory, options);
  EXPECT_EQ(image.cols, layout.size_px.width) << file;
  EXPECT_EQ(image.rows, layout.size_px.height) << file;
  const auto px = [&](relay::sim_world::Vec2 p) { return layout.axes(p.x, p.y); };
  const auto& samples = trajectory.samples();
  const relay::sim_world::Vec2 start = samples.front().robot.position();
  const relay::sim_world::Vec2 end = samples.back().robot.position();
  EXPECT_TRUE(colour_near(image, px(end), kEndColour)) << "no end marker where the run ended";
  // The markers' outlines and labels reach this far around their poses.
  const double marker_m = std::hypot(scenario.robot.length_m, scenario.robot.width_m) / 2.0 + 0.3;
  if (norm(end - start) > 2.0 * marker_m) {
    EXPECT_TRUE(colour_near(image, px(start), kStartColour)) << "no start marker at the start";
  }
  const auto& last = samples.back();
  const auto under_final_obstacle = [&](relay::sim_world::Vec2 p) {
    for (std::size_t i = 0; i < last.boxes.size(); ++i) {
      const auto corners = relay::sim_world::rectangle_corners(
          last.boxes[i], scenario.boxes[i].length_m + 0.05, scenario.boxes[i].width_m + 0.05);
      if (relay::sim_world::point_in_polygon(p, corners)) return true;
    }
    for (std::size_t i = 0; i < last.circles.size(); ++i) {
      if (norm(p - last.circles[i]) <= scenario.circles[i].radius_m + 0.05) return true;
    }
    for (const auto& wall : scenario.walls) {
      if (relay::sim_world::point_segment_distance(p, wall.from_m, wall.to_m) <= 0.05) return true;
    }
    return false;
  };
  int checked = 0;
  for (const auto& sample : samples) {
    const relay::sim_world::Vec2 p = sample.robot.position();
    if (norm(p - start) <= marker_m || norm(p - end) <= marker_m || under_final_obstacle(p)) {
      continue;
    }
    ++checked;
    EXPECT_TRUE(colour_near(image, px(p), kPathColour))
        << "no path at (" << p.x << ", " << p.y << ") m, t = " << sample.time_s << " s";
  }
  expect_obstacles_drawn(image, layout.axes, scenario, last);
  return checked;
}

// The scan plot of `ranges_mm`: its size, the laser on the platform, and a point in the returns'
// colour where every valid range puts its return (returns outside the view, or under the title
// line, are not looked for). Returns how many returns it checked.
inline int expect_scan_plot_shows(const std::filesystem::path& file,
                                  std::span<const std::uint32_t> ranges_mm,
                                  const relay::sim_world::LaserSpec& laser,
                                  const ScanPlotOptions& options = {}) {
  const cv::Mat image = read_png(file);
  if (image.empty()) {
    ADD_FAILURE() << file << " is not a readable PNG";
    return 0;
  }
  EXPECT_EQ(image.cols, options.size_px) << file;
  EXPECT_EQ(image.rows, options.size_px) << file;
  const relay::report::WorldToPixel axes = scan_plot_axes(options);
  const relay::sim_world::Vec2 sensor = laser.mount.position();
  EXPECT_TRUE(colour_near(image, axes(sensor.x, sensor.y), kPlatformColour))
      << "no laser drawn on the platform";
  int checked = 0;
  for (std::size_t i = 0; i < ranges_mm.size(); ++i) {
    const std::uint32_t r = ranges_mm[i];
    if (r < laser.min_range_mm || r > laser.max_range_mm) continue;
    const double a =
        relay::sim_world::LaserGeometry::angle_rad(static_cast<int>(i)) + laser.mount.yaw_rad;
    const double x = sensor.x + std::cos(a) * r / 1000.0;
    const double y = sensor.y + std::sin(a) * r / 1000.0;
    const cv::Point p = axes(x, y);
    if (p.x < 2 || p.y < 30 || p.x >= image.cols - 2 || p.y >= image.rows - 2) continue;
    ++checked;
    EXPECT_TRUE(colour_near(image, p, kReturnColour))
        << "no return drawn for step " << i << " (" << r << " mm)";
  }
  return checked;
}

// True when a pixel within `radius` is `colour` or an anti-aliased blend of it over the
// background at least `weight` of the way to it (what a one-pixel anti-aliased line leaves).
inline bool blend_near(const cv::Mat& image, cv::Point px, const cv::Scalar& colour,
                       double weight = 0.4, int radius = 1) {
  const cv::Scalar& bg = relay::report::palette::kBackground;
  const cv::Vec3d towards(colour[0] - bg[0], colour[1] - bg[1], colour[2] - bg[2]);
  const double length2 = towards.dot(towards);
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const cv::Point p = px + cv::Point(dx, dy);
      if (p.x < 0 || p.y < 0 || p.x >= image.cols || p.y >= image.rows) continue;
      const cv::Vec3b v = image.at<cv::Vec3b>(p);
      const cv::Vec3d off(v[0] - bg[0], v[1] - bg[1], v[2] - bg[2]);
      const double t = off.dot(towards) / length2;
      if (t >= weight && t <= 1.05 && cv::norm(off - towards * t) < 20.0) return true;
    }
  }
  return false;
}

// The paper's thresholds where the scan plot must draw them, each in its colour: the d2 back-off
// and turn lines across the view ahead of the platform's front edge, the d1 lateral lines either
// side of the centre line. Looks at points along each line inside the image and below the title;
// returns and labels drawn over a line may hide a few of them, not most.
inline void expect_scan_thresholds_drawn(const std::filesystem::path& file,
                                         const relay::sim_world::RobotSpec& robot,
                                         const ScanPlotOptions& options = {}) {
  const cv::Mat image = read_png(file);
  ASSERT_FALSE(image.empty()) << file << " is not a readable PNG";
  const relay::report::WorldToPixel axes = scan_plot_axes(options);
  const auto expect_line = [&](cv::Point2d from_m, cv::Point2d to_m, const cv::Scalar& colour,
                               const std::string& what) {
    int looked = 0;
    int drawn = 0;
    for (int k = 1; k < 40; ++k) {
      const cv::Point2d m = from_m + (to_m - from_m) * (k / 40.0);
      const cv::Point p = axes(m.x, m.y);
      if (p.x < 2 || p.y < 30 || p.x >= image.cols - 2 || p.y >= image.rows - 2) continue;
      ++looked;
      if (blend_near(image, p, colour)) ++drawn;
    }
    EXPECT_GE(looked, 10) << what << " is out of view";
    EXPECT_GE(drawn * 10, looked * 8) << what << ": " << drawn << " of " << looked << " points";
  };
  const double front_m = robot.length_m / 2.0;
  const double view_m = options.view_range_m;
  const double back_m = front_m + options.back_mm / 1000.0;
  const double turn_m = front_m + options.turn_mm / 1000.0;
  expect_line({back_m, view_m}, {back_m, -view_m}, kBackOffColour, "the d2 back-off line");
  expect_line({turn_m, view_m}, {turn_m, -view_m}, kTurnColour, "the d2 turn line");
  for (const double side : {1.0, -1.0}) {
    const double y_m = side * options.lateral_mm / 1000.0;
    expect_line({front_m, y_m}, {view_m, y_m}, kLateralColour, "a d1 lateral line");
  }
}

}  // namespace relay::sim_robot::testing

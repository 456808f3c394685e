#include "relay/sim_robot/scan_plot.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/sim_world/world.hpp"

namespace relay::sim_robot {

using relay::sim_world::LaserGeometry;

relay::report::WorldToPixel scan_plot_axes(const ScanPlotOptions& options) {
  if (options.size_px < 200 || !(options.view_range_m > 0.0)) {
    throw std::invalid_argument("scan plot: size_px below 200 or view range not positive");
  }
  const double centre_px = options.size_px / 2.0;
  return relay::report::WorldToPixel::x_up_y_left({centre_px, centre_px},
                                                  options.size_px / (2.0 * options.view_range_m));
}

void write_scan_png(std::span<const std::uint32_t> ranges_mm,
                    const relay::sim_world::RobotSpec& robot,
                    const relay::sim_world::LaserSpec& laser, const std::filesystem::path& file,
                    const ScanPlotOptions& options) {
  if (ranges_mm.size() != LaserGeometry::kBeams) {
    throw std::invalid_argument("scan plot " + file.string() + ": expected " +
                                std::to_string(LaserGeometry::kBeams) + " values, got " +
                                std::to_string(ranges_mm.size()));
  }
  relay::report::PlotCanvas canvas({options.size_px, options.size_px}, scan_plot_axes(options));
  const cv::Point2d sensor(laser.mount.x_m, laser.mount.y_m);
  for (int ring_m = 1; ring_m <= static_cast<int>(options.view_range_m * 1.5); ++ring_m) {
    canvas.circle(sensor, ring_m, relay::report::palette::kGrid, 1);
    canvas.text(std::to_string(ring_m) + " m",
                canvas.to_px(sensor + cv::Point2d(ring_m, 0.0)) + cv::Point(3, -3), 0.4,
                relay::report::palette::kGrid * 0.7);
  }

  // The paper's thresholds, ahead of the front edge.
  const double front_m = robot.length_m / 2.0;
  const double far_m = options.view_range_m * 2.0;
  const auto across = [&](double d2_mm, const cv::Scalar& colour, const std::string& label) {
    const double x = front_m + d2_mm / 1000.0;
    canvas.line({x, far_m}, {x, -far_m}, colour, 1);
    canvas.text(label, canvas.to_px({x, -options.view_range_m}) + cv::Point(-150, -4), 0.45,
                colour);
  };
  across(options.back_mm, kBackOffColour,
         "d2 " + std::to_string(static_cast<int>(options.back_mm)) + " mm");
  across(options.turn_mm, kTurnColour,
         "d2 " + std::to_string(static_cast<int>(options.turn_mm)) + " mm");
  for (const double side : {1.0, -1.0}) {
    const double y = side * options.lateral_mm / 1000.0;
    canvas.line({front_m, y}, {far_m, y}, kLateralColour, 1);
  }
  canvas.text("d1 " + std::to_string(static_cast<int>(options.lateral_mm)) + " mm",
              canvas.to_px({front_m + 0.05, options.lateral_mm / 1000.0}) + cv::Point(-110, 0),
              0.45, kLateralColour);

  std::vector<cv::Point2d> outline;
  for (const relay::sim_world::Vec2& c :
       relay::sim_world::rectangle_corners({0.0, 0.0, 0.0}, robot.length_m, robot.width_m)) {
    outline.emplace_back(c.x, c.y);
  }
  canvas.polygon(outline, kPlatformColour, false, 2);
  cv::circle(canvas.image(), canvas.to_px(sensor), 5, kPlatformColour, cv::FILLED, cv::LINE_AA);

  std::size_t drawn = 0;
  for (std::size_t i = 0; i < ranges_mm.size(); ++i) {
    const std::uint32_t r = ranges_mm[i];
    if (r < laser.min_range_mm || r > laser.max_range_mm) continue;
    const double a = LaserGeometry::angle_rad(static_cast<int>(i)) + laser.mount.yaw_rad;
    const cv::Point2d p = sensor + cv::Point2d(std::cos(a), std::sin(a)) * (r / 1000.0);
    cv::circle(canvas.image(), canvas.to_px(p), 2, kReturnColour, cv::FILLED, cv::LINE_AA);
    ++drawn;
  }
  canvas.text("scan: " + std::to_string(drawn) + " of " + std::to_string(ranges_mm.size()) +
                  " returns, base frame, x forward up",
              {12, 22});
  canvas.save(file, "scan plot");
}

}  // namespace relay::sim_robot

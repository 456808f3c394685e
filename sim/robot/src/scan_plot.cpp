#include "relay/sim_robot/scan_plot.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/sim_world/world.hpp"

namespace relay::sim_robot {

namespace {

using relay::sim_world::LaserGeometry;
using relay::sim_world::Vec2;

const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kRing(225, 225, 225);
const cv::Scalar kPlatform(60, 60, 60);
const cv::Scalar kPoint(200, 90, 20);
const cv::Scalar kBack(30, 30, 210);
const cv::Scalar kLateral(0, 150, 230);
const cv::Scalar kTurn(40, 160, 40);
const cv::Scalar kText(20, 20, 20);

}  // namespace

void write_scan_png(std::span<const std::uint32_t> ranges_mm,
                    const relay::sim_world::RobotSpec& robot,
                    const relay::sim_world::LaserSpec& laser, const std::filesystem::path& file,
                    const ScanPlotOptions& options) {
  if (ranges_mm.size() != LaserGeometry::kBeams) {
    throw std::invalid_argument("scan plot " + file.string() + ": expected " +
                                std::to_string(LaserGeometry::kBeams) + " values, got " +
                                std::to_string(ranges_mm.size()));
  }
  if (options.size_px < 200 || !(options.view_range_m > 0.0)) {
    throw std::invalid_argument("scan plot: size_px below 200 or view range not positive");
  }
  const int size = options.size_px;
  const double px_per_m = size / (2.0 * options.view_range_m);
  cv::Mat image(size, size, CV_8UC3, kBackground);
  // Base frame, x forward pointing up, y left pointing left; the platform centre in the middle.
  const auto to_px = [&](Vec2 p) {
    return cv::Point(static_cast<int>(std::lround(size / 2.0 - p.y * px_per_m)),
                     static_cast<int>(std::lround(size / 2.0 - p.x * px_per_m)));
  };
  const Vec2 sensor = laser.mount.position();
  for (int ring_m = 1; ring_m <= static_cast<int>(options.view_range_m * 1.5); ++ring_m) {
    cv::circle(image, to_px(sensor), static_cast<int>(std::lround(ring_m * px_per_m)), kRing, 1,
               cv::LINE_AA);
    cv::putText(image, std::to_string(ring_m) + " m",
                to_px(sensor + Vec2{static_cast<double>(ring_m), 0.0}) + cv::Point(3, -3),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, kRing * 0.7, 1, cv::LINE_AA);
  }

  // The paper's thresholds, ahead of the front edge.
  const double front_m = robot.length_m / 2.0;
  const double far_m = options.view_range_m * 2.0;
  const auto across = [&](double d2_mm, const cv::Scalar& color, const std::string& label) {
    const double x = front_m + d2_mm / 1000.0;
    cv::line(image, to_px({x, far_m}), to_px({x, -far_m}), color, 1, cv::LINE_AA);
    cv::putText(image, label, to_px({x, -options.view_range_m}) + cv::Point(-150, -4),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, color, 1, cv::LINE_AA);
  };
  across(options.back_mm, kBack, "d2 " + std::to_string(static_cast<int>(options.back_mm)) + " mm");
  across(options.turn_mm, kTurn, "d2 " + std::to_string(static_cast<int>(options.turn_mm)) + " mm");
  for (const double side : {1.0, -1.0}) {
    const double y = side * options.lateral_mm / 1000.0;
    cv::line(image, to_px({front_m, y}), to_px({far_m, y}), kLateral, 1, cv::LINE_AA);
  }
  cv::putText(image, "d1 " + std::to_string(static_cast<int>(options.lateral_mm)) + " mm",
              to_px({front_m + 0.05, options.lateral_mm / 1000.0}) + cv::Point(-110, 0),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, kLateral, 1, cv::LINE_AA);

  const auto outline =
      relay::sim_world::rectangle_corners({0.0, 0.0, 0.0}, robot.length_m, robot.width_m);
  std::vector<cv::Point> outline_px;
  for (const Vec2& c : outline) outline_px.push_back(to_px(c));
  cv::polylines(image, outline_px, true, kPlatform, 2, cv::LINE_AA);
  cv::circle(image, to_px(sensor), 5, kPlatform, cv::FILLED, cv::LINE_AA);

  std::size_t drawn = 0;
  for (std::size_t i = 0; i < ranges_mm.size(); ++i) {
    const std::uint32_t r = ranges_mm[i];
    if (r < laser.min_range_mm || r > laser.max_range_mm) continue;
    const double a = LaserGeometry::angle_rad(static_cast<int>(i)) + laser.mount.yaw_rad;
    const Vec2 p = sensor + Vec2{std::cos(a), std::sin(a)} * (r / 1000.0);
    cv::circle(image, to_px(p), 2, kPoint, cv::FILLED, cv::LINE_AA);
    ++drawn;
  }
  cv::putText(image,
              "scan: " + std::to_string(drawn) + " of " + std::to_string(ranges_mm.size()) +
                  " returns, base frame, x forward up",
              {12, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kText, 1, cv::LINE_AA);

  bool written = false;
  try {
    written = cv::imwrite(file.string(), image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write the scan plot " + file.string() + ": " + e.what());
  }
  if (!written) throw std::runtime_error("cannot write the scan plot " + file.string());
}

}  // namespace relay::sim_robot

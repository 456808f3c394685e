#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <span>

#include "relay/report/plot_canvas.hpp"
#include "relay/sim_world/scenario.hpp"

namespace relay::sim_robot {

struct ScanPlotOptions {
  int size_px = 900;
  double view_range_m = 3.0;  // half-width of the square view around the platform
  // The thresholds of the mobile-robot paper: d2 back-off (450 mm) and turn (1100 mm) ahead of
  // the front edge, d1 lateral (500 mm) from the centre line.
  double back_mm = 450.0;
  double lateral_mm = 500.0;
  double turn_mm = 1100.0;
};

// Where write_scan_png draws a point of the robot's base frame (x forward pointing up, the
// platform centre in the middle of the square image). Throws std::invalid_argument for a size
// below 200 px or a view range that is not positive.
relay::report::WorldToPixel scan_plot_axes(const ScanPlotOptions& options = {});

// The colours of the scan plot's layers (from relay::report's palette).
inline const cv::Scalar& kReturnColour = relay::report::palette::kAccent;
inline const cv::Scalar& kPlatformColour = relay::report::palette::kSolid;
inline const cv::Scalar& kBackOffColour = relay::report::palette::kMark;
inline const cv::Scalar& kLateralColour = relay::report::palette::kCaution;
inline const cv::Scalar& kTurnColour = relay::report::palette::kGo;

// One scan (all 1081 values, steps 0..1080) in the robot's base frame, x forward pointing up:
// the returns as points (return i at the laser's mount position plus range_mm[i] along beam i's
// angle plus the mount's yaw), the platform outline and the laser, range rings every metre, and
// the paper's 450 / 500 / 1100 mm thresholds. Ranges outside the laser's min..max range (error
// codes) are not drawn. Throws std::invalid_argument for a scan of another size,
// std::runtime_error naming the file when it cannot be written.
void write_scan_png(std::span<const std::uint32_t> ranges_mm,
                    const relay::sim_world::RobotSpec& robot,
                    const relay::sim_world::LaserSpec& laser, const std::filesystem::path& file,
                    const ScanPlotOptions& options = {});

}  // namespace relay::sim_robot

#include "relay/decision/decision.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace relay::decision {

Decision decided(Decision decision, relay::MovementMode mode, const char* rule,
                 const PlatformConfig& platform) {
  decision.mode = mode;
  decision.speed_mps = mode == relay::MovementMode::kStop ? 0.0 : platform.speed_mps;
  decision.explanation.rule = rule;
  return decision;
}

ObstaclePoint locate(const PlatformConfig& platform, std::size_t index, double range_mm,
                     double beam_angle_rad) {
  ObstaclePoint p;
  p.beam_index = index;
  p.range_mm = range_mm;
  p.beam_angle_rad = beam_angle_rad;
  const double heading = beam_angle_rad + platform.laser_yaw_rad;
  p.x_mm = platform.laser_x_mm + range_mm * std::cos(heading);
  p.y_mm = platform.laser_y_mm + range_mm * std::sin(heading);
  p.d1_mm = std::abs(p.y_mm);
  p.d2_mm = p.x_mm - platform.length_mm / 2.0;
  p.theta_deg = std::atan2(p.d2_mm, -p.y_mm) * 180.0 / std::numbers::pi;
  return p;
}

std::string DecisionExplanation::to_string() const {
  std::string out = "rule=" + rule + " valid_beams=" + std::to_string(valid_beams);
  if (obstacle) {
    char buffer[192];
    std::snprintf(buffer, sizeof buffer,
                  " beam=%zu range_mm=%.0f angle_deg=%.2f d1_mm=%.1f d2_mm=%.1f theta_deg=%.2f",
                  obstacle->beam_index, obstacle->range_mm,
                  obstacle->beam_angle_rad * 180.0 / std::numbers::pi, obstacle->d1_mm,
                  obstacle->d2_mm, obstacle->theta_deg);
    out += buffer;
  }
  return out;
}

}  // namespace relay::decision

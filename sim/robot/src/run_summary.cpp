#include "relay/sim_robot/run_summary.hpp"

#include <spdlog/fmt/fmt.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace relay::sim_robot {

std::string to_line(const RunSummary& s) {
  return fmt::format(
      "scenario {}: {:.1f} s simulated, distance {:.2f} m, min clearance {:.0f} mm, collisions {}, "
      "final pose ({:.2f} m, {:.2f} m, {:.2f} rad), scans served {}",
      s.scenario, s.duration_s, s.distance_m, s.min_clearance_mm, s.collisions, s.final_pose.x_m,
      s.final_pose.y_m, s.final_pose.yaw_rad, s.scans_served);
}

nlohmann::json to_json(const RunSummary& s) {
  return nlohmann::json{
      {"scenario", s.scenario},
      {"duration_s", s.duration_s},
      {"distance_m", s.distance_m},
      {"min_clearance_mm", s.min_clearance_mm},
      {"collisions", s.collisions},
      {"final_pose",
       {{"x_m", s.final_pose.x_m}, {"y_m", s.final_pose.y_m}, {"yaw_rad", s.final_pose.yaw_rad}}},
      {"scans_served", s.scans_served},
  };
}

void write_summary_json(const RunSummary& summary, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << to_json(summary).dump(2) << "\n";
  out.flush();
  if (!out) throw std::runtime_error("cannot write the run summary to " + file.string());
}

}  // namespace relay::sim_robot

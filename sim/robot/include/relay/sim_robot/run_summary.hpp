#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "relay/sim_world/geometry.hpp"

namespace relay::sim_robot {

// The figures of one simulated run, as printed at exit and exported for the job summary.
struct RunSummary {
  std::string scenario;
  double duration_s = 0.0;  // simulated time
  double distance_m = 0.0;
  double min_clearance_mm = 0.0;  // footprint to nearest obstacle, measured by the world
  std::uint64_t collisions = 0;   // times the footprint went from free to overlapping
  relay::sim_world::Pose2D final_pose;
  std::uint64_t scans_served = 0;
};

// "distance 3.21 m, min clearance 512 mm, collisions 0, ..." on one line.
std::string to_line(const RunSummary& summary);
nlohmann::json to_json(const RunSummary& summary);
// Throws std::runtime_error naming the file when it cannot be written.
void write_summary_json(const RunSummary& summary, const std::filesystem::path& file);

}  // namespace relay::sim_robot

#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "relay/sim_conveyor/conveyor_scenario.hpp"
#include "relay/sim_conveyor/frame_truth.hpp"

namespace relay::sim_conveyor {

// The ground truth of a run as JSON lines, one object per frame:
//
//   {"t_s":12.5,"belt_speed_mm_s":17.12,"belt_travel_mm":212.4,"light_gain":1.031,
//    "light_offset_grey":-1.2,"lamp_on":false,"arrived":3,"removed":0,"departed":0,
//    "width_px":640,"height_px":480,"px_per_mm":1.36,
//    "parts":[{"id":2,"x_mm":101.3,"y_mm":103.9,"orientation_deg":-7.25,"colour":"red",
//              "on_belt":true,"entered_at_s":6.02,"u_px":137.8,"v_px":141.3,"visible":true,
//              "fully_inside":true}, ...]}
//
// "parts" lists every part of the world at that frame, visible or not; "arrived", "removed" and
// "departed" count since the start the parts put on the belt, taken off it by remove_part() and
// run off its downstream end. Each line is flushed as written, so a judge can read the file
// while the simulator runs and a killed simulator loses nothing it logged.
class GroundTruthLog {
 public:
  // Throws std::runtime_error when the file cannot be created.
  GroundTruthLog(const std::filesystem::path& path, const ConveyorScenario& scenario);
  ~GroundTruthLog();
  GroundTruthLog(const GroundTruthLog&) = delete;
  GroundTruthLog& operator=(const GroundTruthLog&) = delete;

  // Throws std::runtime_error when the line cannot be written (disk full).
  void write(const FrameTruth& truth);

  // One line as write() puts it, without the newline; colour names from `scenario`.
  static std::string format(const FrameTruth& truth, const ConveyorScenario& scenario);

 private:
  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
  ConveyorScenario scenario_;
};

}  // namespace relay::sim_conveyor

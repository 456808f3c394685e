#pragma once

#include <opencv2/core/mat.hpp>
#include <vector>

#include "relay/sim_conveyor/conveyor_scenario.hpp"

namespace relay::sim_conveyor {

// The image rows the belt band covers, and for each the share of its pixels' height that is
// belt (1 inside, less on the two edge rows), so the band's edges are anti-aliased too.
struct BeltRows {
  int first_row = 0;
  std::vector<float> weight;
};

BeltRows belt_rows(const BeltSpec& belt, double px_per_mm, int height_px);

// The reflectance (0..255, CV_32FC3) of everything that does not move, at the camera's
// resolution: the table with its grain, the belt's side rails, the bin, the robot's base with
// the reference mark at its centre. The belt band itself is left at the belt's plain colour; the
// camera draws the moving belt over it.
cv::Mat paint_surround(const ConveyorScenario& scenario, int width_px, int height_px);

}  // namespace relay::sim_conveyor

#pragma once

#include <cstddef>
#include <vector>

#include "relay/sim_conveyor/belt_world.hpp"
#include "relay/sim_conveyor/lighting.hpp"

namespace relay::sim_conveyor {

struct PartInFrame {
  Part part;
  // The footprint's centre in the image (x_mm and y_mm times px_per_mm): what the centroid of
  // the part's pixels measures. The camera is orthographic at the belt plane: the 5 mm height of
  // a real part would move its top face outwards by 0.7 % of its distance from the image centre
  // (up to 2.3 px at 640x480), which is not modelled.
  double u_px = 0.0;
  double v_px = 0.0;
  bool visible = false;       // some of the footprint is in the picture
  bool fully_inside = false;  // all of it lies within pixel centres 0..width-1, 0..height-1
};

// The ground truth of one frame.
struct FrameTruth {
  double time_s = 0.0;
  int width_px = 0;
  int height_px = 0;
  double px_per_mm = 0.0;
  double belt_speed_mm_s = 0.0;
  double belt_travel_mm = 0.0;
  LightState light;
  std::vector<PartInFrame> parts;  // every part of the world, visible or not, in arrival order
  std::size_t arrived_count = 0;
  std::size_t removed_count = 0;
  std::size_t departed_count = 0;
};

// The truth of a frame of `world` as a width_px x height_px camera sees it at time_s, the light
// being `lighting`'s then. Kept apart from rendering so that a judge can have it without a frame.
FrameTruth frame_truth(const BeltWorld& world, const Lighting& lighting, double time_s,
                       int width_px, int height_px);

}  // namespace relay::sim_conveyor

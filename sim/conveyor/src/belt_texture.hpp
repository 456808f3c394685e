#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "relay/sim_conveyor/conveyor_scenario.hpp"

namespace relay::sim_conveyor {

// The belt's surface over one loop, at the camera's resolution, and the belt as it lies after a
// given travel. The texture is smooth at the pixel scale (its finest grain is a Gaussian of at
// least 0.8 px), so a shift by a fraction of a pixel is drawn by linear interpolation between
// the two nearest whole-pixel shifts with next to no loss of contrast: from frame to frame a
// belt pixel changes by the grain's slope times the sub-pixel motion, as a filmed belt does, and
// never by the jump a whole-pixel shift would make every pixel or so of travel.
class BeltTexture {
 public:
  // `rows` image rows of belt, `width_px` the image's width.
  BeltTexture(const BeltSpec& belt, double px_per_mm, int rows, int width_px, std::uint64_t seed);

  // The belt after `travel_mm` into `out` (rows x width_px, CV_32FC3, reflectance 0..255).
  void draw(double travel_mm, cv::Mat& out) const;
  int loop_px() const { return loop_px_; }

 private:
  double px_per_mm_;
  int loop_px_;
  int width_px_;
  cv::Mat extended_;  // the loop followed by its first width_px + 1 columns again
};

}  // namespace relay::sim_conveyor

#pragma once

#include <optional>

#include "relay/cell/cell_points.hpp"
#include "relay/cell/part_motion.hpp"
#include "relay/cell/pixel_scale.hpp"

namespace relay::cell {

// An open time interval; either end may be infinite.
struct TimeInterval {
  double begin_s = 0.0;
  double end_s = 0.0;
};

// The part of the belt the arm works on, the paper's test X_wmin < X < X_wmax and
// Y_min < Y < Y_wmax, in cell-plane millimetres. Strict on every side, as the paper writes it: a
// part on the border is outside.
class WorkVolume {
 public:
  // Throws std::invalid_argument unless every bound is finite and each minimum is below its
  // maximum.
  WorkVolume(double x_min_mm, double x_max_mm, double y_min_mm, double y_max_mm);
  // The same from two opposite corners in pixels (any order of corners).
  static WorkVolume from_pixels(ImagePoint corner_a, ImagePoint corner_b, const PixelScale& scale);

  bool contains(PlanePoint point) const;  // false for NaN coordinates
  bool contains(ImagePoint point, const PixelScale& scale) const;

  // When a part on a straight path is inside: the open interval of times, infinite on both
  // sides for a part at rest inside; nullopt when the path misses the volume (or any figure is
  // not finite).
  std::optional<TimeInterval> crossing(const PartMotion& part) const;

  double x_min_mm() const { return x_min_mm_; }
  double x_max_mm() const { return x_max_mm_; }
  double y_min_mm() const { return y_min_mm_; }
  double y_max_mm() const { return y_max_mm_; }

 private:
  double x_min_mm_;
  double x_max_mm_;
  double y_min_mm_;
  double y_max_mm_;
};

}  // namespace relay::cell

#pragma once

#include "relay/cell/cell_error.hpp"
#include "relay/cell/cell_points.hpp"

namespace relay::cell {

// Pixels per millimetre on the belt plane for one resolution of the overhead camera. The camera
// looks straight down, so one scale serves both image axes (the paper's 1.36 px/mm at 640x480,
// camera 700 mm above the belt).
class PixelScale {
 public:
  // Throws std::invalid_argument unless px_per_mm is finite and > 0: a scale is configuration.
  explicit PixelScale(double px_per_mm);

  // Calibration from two marks in an image whose distance on the belt is known. Returns an
  // error (not an exception) because the marks come from a measurement: coincident marks, a
  // non-positive distance or a non-finite value are refused with the figures.
  static CellResult<PixelScale> from_marks(ImagePoint first, ImagePoint second, double distance_mm);

  // The same camera at another resolution: the scale grows with the frame width (1.36 px/mm at
  // 640 wide is 2.72 at 1280 and 0.68 at 320). Throws std::invalid_argument unless both widths
  // are finite and > 0.
  PixelScale at_width(double calibrated_width_px, double width_px) const;

  double px_per_mm() const { return px_per_mm_; }

  double to_mm(double length_px) const { return length_px / px_per_mm_; }
  double to_px(double length_mm) const { return length_mm * px_per_mm_; }
  PlanePoint to_plane(ImagePoint point) const;
  ImagePoint to_image(PlanePoint point) const;

 private:
  double px_per_mm_;
};

}  // namespace relay::cell

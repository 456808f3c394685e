#pragma once

namespace relay::cell {

// A pixel position in the overhead camera's image: u to the right, v down, (0, 0) the top-left
// pixel. The belt moves along +u.
struct ImagePoint {
  double u_px = 0.0;
  double v_px = 0.0;

  friend bool operator==(const ImagePoint&, const ImagePoint&) = default;
};

// A position on the belt plane in the cell plane frame: the image axes scaled to millimetres
// (x_mm = u_px / px_per_mm, y_mm = v_px / px_per_mm), so y points down the image as v does.
struct PlanePoint {
  double x_mm = 0.0;
  double y_mm = 0.0;

  friend bool operator==(const PlanePoint&, const PlanePoint&) = default;
};

// A velocity in the cell plane frame.
struct PlaneVelocity {
  double vx_mm_s = 0.0;
  double vy_mm_s = 0.0;

  friend bool operator==(const PlaneVelocity&, const PlaneVelocity&) = default;
};

double distance_mm(PlanePoint from, PlanePoint to);
double distance_px(ImagePoint from, ImagePoint to);
double speed_mm_s(PlaneVelocity velocity);

}  // namespace relay::cell

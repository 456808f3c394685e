#pragma once

#include "relay/cell/cell_error.hpp"
#include "relay/cell/cell_points.hpp"

namespace relay::cell {

// The rotation of the robot base from its home direction A->C to the pick direction A->P.
// Counter-clockwise seen from above is positive (REP-103). The image's v axis points down, so an
// image vector (du, dv) is (du, -dv) seen from above: the paper's P4 above and slightly right of
// A is +86.79 degrees, not -86.79.
struct BaseAngle {
  double signed_deg = 0.0;     // in (-180, 180]
  double magnitude_deg = 0.0;  // |signed_deg|, the paper's "computed angle", in [0, 180]
};

// From image points. kZeroLength when A coincides with C or with P (no direction), kNonFinite
// for NaN or infinite coordinates.
CellResult<BaseAngle> base_angle(ImagePoint base_a, ImagePoint home_c, ImagePoint pick_p);
// The same in the cell plane frame, whose y also points down the image.
CellResult<BaseAngle> base_angle(PlanePoint base_a, PlanePoint home_c, PlanePoint pick_p);

}  // namespace relay::cell

#include "relay/cell/cell_points.hpp"

#include <cmath>

namespace relay::cell {

double distance_mm(PlanePoint from, PlanePoint to) {
  return std::hypot(to.x_mm - from.x_mm, to.y_mm - from.y_mm);
}

double distance_px(ImagePoint from, ImagePoint to) {
  return std::hypot(to.u_px - from.u_px, to.v_px - from.v_px);
}

double speed_mm_s(PlaneVelocity velocity) {
  return std::hypot(velocity.vx_mm_s, velocity.vy_mm_s);
}

}  // namespace relay::cell

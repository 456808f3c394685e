#pragma once

#include "relay/cell/cell_points.hpp"

namespace relay::cell {

// A part moving at constant velocity on the belt: where it is at t0_s and how fast it goes.
struct PartMotion {
  double t0_s = 0.0;
  PlanePoint position;
  PlaneVelocity velocity;

  PlanePoint position_at(double time_s) const {
    const double dt_s = time_s - t0_s;
    return {position.x_mm + velocity.vx_mm_s * dt_s, position.y_mm + velocity.vy_mm_s * dt_s};
  }
};

}  // namespace relay::cell

#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "relay/sim_conveyor/belt_world.hpp"
#include "relay/sim_conveyor/cell_layout.hpp"

namespace relay::sim_conveyor {

// A part's square footprint in image pixels.
struct Footprint {
  PointPx centre;
  double half_px = 0.0;  // half the side
  double cos = 1.0;      // of the orientation
  double sin = 0.0;

  static Footprint of(const Part& part, double size_mm, double px_per_mm) {
    const double a = part.orientation_deg * 3.14159265358979323846 / 180.0;
    return {{part.x_mm * px_per_mm, part.y_mm * px_per_mm},
            size_mm * px_per_mm / 2.0,
            std::cos(a),
            std::sin(a)};
  }

  std::array<PointPx, 4> corners() const {
    std::array<PointPx, 4> out;
    const double s[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int i = 0; i < 4; ++i) {
      const double a = s[i][0] * half_px;
      const double b = s[i][1] * half_px;
      out[static_cast<std::size_t>(i)] = {centre.u_px + a * cos - b * sin,
                                          centre.v_px + a * sin + b * cos};
    }
    return out;
  }

  // The share of the pixel round (u, v) the square covers. Exact for a square along the axes
  // (the product of the overlaps of a unit interval with the sides' span); for a turned one the
  // same product in the square's own axes, which errs only at the corners and is symmetric about
  // the centre, so the pixels' weighted centroid stays on the centre.
  double coverage(double u, double v) const {
    const double du = u - centre.u_px;
    const double dv = v - centre.v_px;
    const double a = std::abs(du * cos + dv * sin);
    const double b = std::abs(-du * sin + dv * cos);
    return overlap(a, half_px) * overlap(b, half_px);
  }

  // How much of the unit interval round a (>= 0) lies within [-half, half].
  static double overlap(double a, double half) {
    return std::max(0.0, std::min(a + 0.5, half) - std::max(a - 0.5, -half));
  }
};

}  // namespace relay::sim_conveyor

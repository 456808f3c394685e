#include "relay/sim_conveyor/frame_truth.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "footprint.hpp"

namespace relay::sim_conveyor {

namespace {

// Separating axes: the footprint and the rectangle [lo, hi] overlap unless one of the
// rectangle's axes or the square's two axes separates them.
bool overlaps(const Footprint& f, double u_lo, double v_lo, double u_hi, double v_hi) {
  const auto corners = f.corners();
  double min_u = corners[0].u_px, max_u = corners[0].u_px;
  double min_v = corners[0].v_px, max_v = corners[0].v_px;
  for (const PointPx& c : corners) {
    min_u = std::min(min_u, c.u_px);
    max_u = std::max(max_u, c.u_px);
    min_v = std::min(min_v, c.v_px);
    max_v = std::max(max_v, c.v_px);
  }
  if (max_u < u_lo || min_u > u_hi || max_v < v_lo || min_v > v_hi) return false;
  const std::array<PointPx, 4> rect{PointPx{u_lo, v_lo}, PointPx{u_hi, v_lo}, PointPx{u_hi, v_hi},
                                    PointPx{u_lo, v_hi}};
  for (const auto& [au, av] : {std::pair{f.cos, f.sin}, std::pair{-f.sin, f.cos}}) {
    const double centre = f.centre.u_px * au + f.centre.v_px * av;
    double lo = 1e300, hi = -1e300;
    for (const PointPx& c : rect) {
      const double p = c.u_px * au + c.v_px * av;
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    if (hi < centre - f.half_px || lo > centre + f.half_px) return false;
  }
  return true;
}

}  // namespace

FrameTruth frame_truth(const BeltWorld& world, const Lighting& lighting, double time_s,
                       int width_px, int height_px) {
  FrameTruth truth;
  truth.time_s = time_s;
  truth.width_px = width_px;
  truth.height_px = height_px;
  truth.px_per_mm = px_per_mm(width_px);
  truth.belt_speed_mm_s = world.belt_speed_mm_s();
  truth.belt_travel_mm = world.belt_travel_mm();
  truth.light = lighting.at(time_s);
  truth.arrived_count = world.arrived_count();
  truth.removed_count = world.removed_count();
  truth.departed_count = world.departed_count();
  truth.parts.reserve(world.parts().size());
  const double size_mm = world.scenario().parts.size_mm;
  for (const Part& part : world.parts()) {
    const Footprint f = Footprint::of(part, size_mm, truth.px_per_mm);
    PartInFrame p;
    p.part = part;
    p.u_px = f.centre.u_px;
    p.v_px = f.centre.v_px;
    // A pixel stands for the square of side 1 round its centre.
    p.visible = overlaps(f, -0.5, -0.5, width_px - 0.5, height_px - 0.5);
    const auto corners = f.corners();
    p.fully_inside = std::all_of(corners.begin(), corners.end(), [&](const PointPx& c) {
      return c.u_px >= 0.0 && c.u_px <= width_px - 1.0 && c.v_px >= 0.0 &&
             c.v_px <= height_px - 1.0;
    });
    truth.parts.push_back(p);
  }
  return truth;
}

}  // namespace relay::sim_conveyor

#pragma once

#include <cstdint>
#include <numbers>
#include <vector>

#include "relay/decision/range_scan.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::decision::testing {

// Ranges ray cast by sim_world (one per UST-10LX step, from its first step) as the policies read
// a scan.
inline RangeScan view_of(const std::vector<std::uint32_t>& ranges) {
  using sim_world::LaserGeometry;
  RangeScan scan;
  scan.angle_min_rad = LaserGeometry::angle_rad(LaserGeometry::kFirstStep);
  scan.angle_increment_rad = 2.0 * std::numbers::pi / LaserGeometry::kStepsPerTurn;
  scan.ranges_mm = ranges;
  return scan;
}

}  // namespace relay::decision::testing

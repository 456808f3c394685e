#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace relay::decision {

// What a policy needs from one laser scan, without depending on the driver that produced it.
// relay::laser::LaserScan maps onto it field by field (angle_min_rad, angle_increment_rad,
// ranges_mm, max_range_mm). The ranges are viewed, not copied: keep the scan alive while deciding.
struct RangeScan {
  double angle_min_rad = 0.0;        // beam 0, sensor frame, REP-103 (0 ahead, + to the left)
  double angle_increment_rad = 0.0;  // between consecutive beams
  std::span<const std::uint32_t> ranges_mm;
  std::uint32_t min_valid_mm = 20;  // below: SCIP error codes, not distances
  std::uint32_t max_valid_mm = 30000;

  std::size_t size() const { return ranges_mm.size(); }
  double angle_rad(std::size_t i) const {
    return angle_min_rad + angle_increment_rad * static_cast<double>(i);
  }
  bool is_valid(std::size_t i) const {
    return ranges_mm[i] >= min_valid_mm && ranges_mm[i] <= max_valid_mm;
  }
};

}  // namespace relay::decision

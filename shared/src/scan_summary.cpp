#include "relay/scan_summary.hpp"

#include <cstddef>

namespace relay {

ScanSummary summarize_scan(std::span<const std::int32_t> ranges_mm, std::int32_t start_step,
                           double angle_min_rad, double angle_step_rad) {
  ScanSummary summary;
  summary.points = static_cast<std::int32_t>(ranges_mm.size());
  std::size_t nearest_index = 0;
  for (std::size_t i = 0; i < ranges_mm.size(); ++i) {
    const std::int32_t range = ranges_mm[i];
    if (range < kMinValidRangeMm) continue;
    ++summary.valid_points;
    // Strictly less: the first occurrence of the minimum wins, as SQL's ORDER BY r, i LIMIT 1.
    if (!summary.has_nearest || range < summary.nearest_mm) {
      summary.has_nearest = true;
      summary.nearest_mm = range;
      nearest_index = i;
    }
  }
  if (summary.has_nearest) {
    // In 64 bits: start_step + index cannot overflow signed arithmetic; sensor steps fit int32.
    summary.nearest_step = static_cast<std::int32_t>(static_cast<std::int64_t>(start_step) +
                                                     static_cast<std::int64_t>(nearest_index));
    // A rounded multiply, then a rounded add, as PostgreSQL's float8 does for
    // p_angle_min_rad + (n.i - 1) * p_angle_step_rad. A fused multiply-add would round once and
    // could differ in the last bit, so CMake builds this file with -ffp-contract=off.
    summary.nearest_angle_rad = angle_min_rad + static_cast<double>(nearest_index) * angle_step_rad;
  }
  return summary;
}

}  // namespace relay

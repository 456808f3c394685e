#pragma once

#include <cstdint>
#include <span>

namespace relay {

// The per-scan summary stored next to each scan (`laser_scan_data`), the same rule as SQL
// `laser_scan_summary` (schema/009), so rows the writer summarizes in C++ and rows the view's
// trigger summarizes in SQL answer the history questions identically.
struct ScanSummary {
  std::int32_t points = 0;
  std::int32_t valid_points = 0;
  bool has_nearest = false;  // false: no valid return (the SQL columns are NULL)
  std::int32_t nearest_mm = 0;
  std::int32_t nearest_step = 0;
  double nearest_angle_rad = 0.0;
};

// Shorter ranges are the sensor's error codes, not distances.
inline constexpr std::int32_t kMinValidRangeMm = 20;

// The nearest valid range, among equal ranges the lowest step; its angle is
// angle_min_rad + index * angle_step_rad in double, the float8 arithmetic SQL does.
ScanSummary summarize_scan(std::span<const std::int32_t> ranges_mm, std::int32_t start_step,
                           double angle_min_rad, double angle_step_rad);

}  // namespace relay

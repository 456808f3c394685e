#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace relay::dbcli {

// One laser return as the paper's sensor data table stores it.
struct ScanPoint {
  std::int32_t step = 0;
  std::int32_t data_mm = 0;
  std::int32_t timestamp_ms = 0;
  std::string time;  // host time as text, varchar(50)
};

// One transmission of the paper's experiment: one UST-10LX scan.
struct Transmission {
  std::int32_t robot_id = 0;
  std::int64_t scan_seq = 0;
  std::int32_t sensor_time_ms = 0;
  std::string host_time;  // timestamptz text
  std::vector<ScanPoint> points;
};

// A plausible scan of a rectangular room (deterministic from `seed`), `points` returns long.
Transmission make_transmission(std::int32_t robot_id, std::int64_t scan_seq, int points,
                               unsigned seed);

}  // namespace relay::dbcli

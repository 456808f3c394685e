#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "relay/command.hpp"

namespace relay::outbox {

// One laser scan as laser_scans stores it (and, when configured, as the paper's per-point rows).
struct ScanRecord {
  std::int32_t robot_id = 0;
  std::int64_t scan_seq = 0;
  std::int32_t sensor_time_ms = 0;
  TimePoint host_time{};
  // The sensor's time of step 0 on the host's clock and the mapping that gave it (schema/015);
  // all absent when the sensor took no part in a time adjustment.
  std::optional<TimePoint> sensor_time;
  std::optional<double> clock_offset_ms;
  std::optional<double> clock_drift_ppm;
  std::int32_t start_step = 0;
  std::int32_t end_step = 0;
  double angle_min_rad = 0.0;
  double angle_step_rad = 0.0;
  std::vector<std::int32_t> ranges_mm;
  std::vector<std::int32_t> intensities;  // empty when the sensor sent none
};

// One perception result (a row of `detections`).
struct DetectionRecord {
  std::int32_t robot_id = 0;
  std::int64_t frame_seq = 0;
  std::string kind;  // target, moving, obstacle, grasp
  std::int32_t idx = 0;
  TimePoint time{};
  std::optional<std::array<std::int32_t, 4>> box;  // x, y, w, h in pixels
  std::vector<double> corners;                     // x0, y0, ..., x3, y3
  std::optional<double> score;
  std::optional<std::int32_t> inliers;
};

// One command row. Its seq is left to the database, which assigns it when the outbox stores the
// row (reserve_command_seq), so no writer's seqs can contradict another's commit order.
struct CommandRecord {
  Command command;
  // Set by Outbox::push: the run's count of commands queued so far. With the run id it names the
  // command across attempts, so a batch sent again after a lost commit reply stores nothing twice.
  std::int64_t host_ref = 0;
};

}  // namespace relay::outbox

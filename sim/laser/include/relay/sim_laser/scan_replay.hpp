#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relay::db {
class Connection;
}

namespace relay::sim_laser {

// One row of laser_scans (schema/001_core.sql), as recorded from the sensor.
struct RecordedScan {
  std::int64_t scan_seq = 0;
  std::int64_t sensor_time_ms = 0;
  std::string host_time;  // timestamptz as PostgreSQL prints it
  int start_step = 0;
  int end_step = 1080;
  std::vector<std::uint32_t> ranges_mm;
  std::vector<std::uint32_t> intensities;  // empty when the row has none
};

// PostgreSQL's text form of a one-dimensional integer array, "{1,2,3}" ("{}" is empty), to
// values. Throws std::invalid_argument quoting the text for anything else: NULL elements,
// negative or non-numeric values, values above 2^32-1, nested arrays, missing braces
// (db::parse_array, whose db::ArrayTextError is a std::invalid_argument).
std::vector<std::uint32_t> parse_int_array(std::string_view text);

struct ReplaySelection {
  std::int64_t robot_id = 0;
  // Bounds on host_time, inclusive, in any form PostgreSQL accepts as timestamptz.
  std::optional<std::string> from;
  std::optional<std::string> to;
};

// The selected scans ordered by host_time, scan_seq. Throws what relay::db throws (with
// SQLSTATE) for database errors and std::runtime_error naming the scan for a row whose steps
// lie outside 0..1080 or whose arrays do not match its step range.
std::vector<RecordedScan> load_recorded_scans(db::Connection& connection,
                                              const ReplaySelection& selection);

// Plays recorded scans back as full 1081-value scans (steps outside a row's start..end carry
// the no-return code). Pace: either the recorded one, from the sensor timestamps (wrapping at
// 2^24 ms; a gap that is zero, negative after unwrapping or longer than max_gap_s counts as one
// 25 ms period), or one scan per call.
class ScanReplay {
 public:
  static constexpr double kScanPeriodS = 0.025;
  static constexpr double kMaxGapS = 5.0;

  // Throws std::invalid_argument when `scans` is empty.
  explicit ScanReplay(std::vector<RecordedScan> scans, bool loop = true,
                      std::uint32_t no_return_code = 1);

  // The scan current `elapsed_s` after the replay started, at the recorded pace. Past the end:
  // from the beginning again when looping, else the last scan.
  const std::vector<std::uint32_t>& at(double elapsed_s);
  // The next scan in order, one per call (fixed pace); wraps or repeats the last as above.
  const std::vector<std::uint32_t>& next();

  std::size_t size() const { return full_scans_.size(); }
  // Index of the scan returned last.
  std::size_t position() const { return position_; }
  // Recorded time from the first scan to the last, seconds.
  double recorded_span_s() const { return offsets_s_.back(); }
  const RecordedScan& recorded(std::size_t index) const { return scans_.at(index); }

 private:
  std::vector<RecordedScan> scans_;
  std::vector<std::vector<std::uint32_t>> full_scans_;
  std::vector<double> offsets_s_;  // from the first scan
  bool loop_;
  std::size_t position_ = 0;
  bool started_ = false;
};

}  // namespace relay::sim_laser

#include "relay/sim_laser/scan_replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "relay/db/array_text.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/params.hpp"
#include "relay/db/result.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_laser {

namespace {

using relay::sim_world::LaserGeometry;

}  // namespace

std::vector<std::uint32_t> parse_int_array(std::string_view text) {
  return db::parse_array<std::uint32_t>(text);
}

std::vector<RecordedScan> load_recorded_scans(db::Connection& connection,
                                              const ReplaySelection& selection) {
  const db::Result result = connection.exec(
      "SELECT scan_seq, sensor_time_ms, host_time, start_step, end_step, ranges_mm, intensities "
      "FROM laser_scans WHERE robot_id = $1 "
      "AND ($2::timestamptz IS NULL OR host_time >= $2::timestamptz) "
      "AND ($3::timestamptz IS NULL OR host_time <= $3::timestamptz) "
      "ORDER BY host_time, scan_seq",
      db::Params().add(selection.robot_id).add(selection.from).add(selection.to));
  std::vector<RecordedScan> scans;
  scans.reserve(static_cast<std::size_t>(result.rows()));
  for (int row = 0; row < result.rows(); ++row) {
    RecordedScan scan;
    scan.scan_seq = result.int64(row, 0);
    scan.sensor_time_ms = result.int64(row, 1);
    scan.host_time = std::string(result.text(row, 2));
    scan.start_step = static_cast<int>(result.int64(row, 3));
    scan.end_step = static_cast<int>(result.int64(row, 4));
    const std::string where = "laser_scans robot " + std::to_string(selection.robot_id) +
                              " scan_seq " + std::to_string(scan.scan_seq);
    try {
      scan.ranges_mm = parse_int_array(result.text(row, 5));
      if (!result.is_null(row, 6)) scan.intensities = parse_int_array(result.text(row, 6));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(where + ": " + e.what());
    }
    if (scan.start_step < LaserGeometry::kFirstStep || scan.end_step > LaserGeometry::kLastStep ||
        scan.start_step > scan.end_step) {
      throw std::runtime_error(where + ": steps " + std::to_string(scan.start_step) + ".." +
                               std::to_string(scan.end_step) + " outside 0..1080");
    }
    if (scan.ranges_mm.size() != static_cast<std::size_t>(scan.end_step - scan.start_step + 1)) {
      throw std::runtime_error(where + ": " + std::to_string(scan.ranges_mm.size()) +
                               " ranges for steps " + std::to_string(scan.start_step) + ".." +
                               std::to_string(scan.end_step));
    }
    scans.push_back(std::move(scan));
  }
  return scans;
}

ScanReplay::ScanReplay(std::vector<RecordedScan> scans, bool loop, std::uint32_t no_return_code)
    : scans_(std::move(scans)), loop_(loop) {
  if (scans_.empty()) throw std::invalid_argument("scan replay: no scans to replay");
  full_scans_.reserve(scans_.size());
  offsets_s_.reserve(scans_.size());
  for (std::size_t i = 0; i < scans_.size(); ++i) {
    const RecordedScan& scan = scans_[i];
    std::vector<std::uint32_t> full(LaserGeometry::kBeams, no_return_code);
    const std::size_t first = static_cast<std::size_t>(std::max(scan.start_step, 0));
    for (std::size_t k = 0; k < scan.ranges_mm.size() && first + k < full.size(); ++k) {
      full[first + k] = scan.ranges_mm[k];
    }
    full_scans_.push_back(std::move(full));
    if (i == 0) {
      offsets_s_.push_back(0.0);
      continue;
    }
    const std::int64_t modulus = relay::laser::kScipTimestampModulus;
    const std::int64_t delta_ms =
        ((scan.sensor_time_ms - scans_[i - 1].sensor_time_ms) % modulus + modulus) % modulus;
    double gap_s = static_cast<double>(delta_ms) / 1000.0;
    if (gap_s <= 0.0 || gap_s > kMaxGapS) gap_s = kScanPeriodS;
    offsets_s_.push_back(offsets_s_.back() + gap_s);
  }
}

const std::vector<std::uint32_t>& ScanReplay::at(double elapsed_s) {
  if (!std::isfinite(elapsed_s) || elapsed_s < 0.0) elapsed_s = 0.0;
  const double cycle_s = offsets_s_.back() + kScanPeriodS;
  if (loop_) {
    elapsed_s = std::fmod(elapsed_s, cycle_s);
  } else if (elapsed_s > offsets_s_.back()) {
    elapsed_s = offsets_s_.back();
  }
  // The last scan recorded at or before elapsed_s.
  const auto it = std::upper_bound(offsets_s_.begin(), offsets_s_.end(), elapsed_s);
  position_ = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - offsets_s_.begin() - 1, 0));
  started_ = true;
  return full_scans_[position_];
}

const std::vector<std::uint32_t>& ScanReplay::next() {
  if (!started_) {
    started_ = true;
    position_ = 0;
  } else if (position_ + 1 < full_scans_.size()) {
    ++position_;
  } else if (loop_) {
    position_ = 0;
  }
  return full_scans_[position_];
}

}  // namespace relay::sim_laser

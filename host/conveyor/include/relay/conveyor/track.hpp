#pragma once

// A part followed across frames: its id, its state and the history of where it was seen, which
// the cell fits for the belt speed. Plain data, pixels and seconds.
#include <cstdint>
#include <string_view>
#include <vector>

#include "relay/conveyor/part.hpp"

namespace relay::conveyor {

struct TrackSample {
  double time_s = 0.0;
  double u_px = 0.0;
  double v_px = 0.0;
  // The part touched the border: its centroid is biased, so a speed fit should leave it out.
  bool partial = false;
};

enum class TrackStatus {
  kTentative,  // seen fewer than confirm_hits times: may still be noise
  kConfirmed,
};

std::string_view to_string(TrackStatus status);

struct Track {
  std::uint64_t id = 0;  // from 1, never reused by the tracker that made it
  TrackStatus status = TrackStatus::kTentative;
  int hits = 0;                      // frames with an associated detection
  int consecutive_misses = 0;        // frames since the last one
  std::vector<TrackSample> history;  // associated detections only, oldest first
  Part last_part;                    // the last associated detection
  // Constant-velocity fit over the recent samples (the belt's velocity before there are two).
  double velocity_u_px_s = 0.0;
  double velocity_v_px_s = 0.0;
  bool velocity_fitted = false;  // false: seen once, the velocity is the belt's or the prior
  // The fit's position at anchor_time_s; predictions are anchor + velocity * (t - anchor_time_s).
  double anchor_time_s = 0.0;
  double anchor_u_px = 0.0;
  double anchor_v_px = 0.0;
  // Where the fit puts the part at the last update's time (the detection's neighbourhood when it
  // was seen, the coasting estimate when it was missed).
  double predicted_u_px = 0.0;
  double predicted_v_px = 0.0;

  const TrackSample& last_sample() const { return history.back(); }
};

}  // namespace relay::conveyor

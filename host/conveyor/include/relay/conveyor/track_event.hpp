#pragma once

// What happened to a track in one update, for the cell's planner and its log.
#include <cstdint>
#include <string_view>

namespace relay::conveyor {

enum class TrackEventKind {
  kAppeared,   // new tentative track from a detection no track claimed
  kConfirmed,  // reached confirm_hits: a part, not noise
  kLost,       // missed drop_after_misses frames in a row inside the image
  kLeft,       // left the image: missed while its last sight touched the border it moves to, or
               // predicted outside the image
};

std::string_view to_string(TrackEventKind kind);

struct TrackEvent {
  TrackEventKind kind = TrackEventKind::kAppeared;
  std::uint64_t track_id = 0;
  double time_s = 0.0;
  // Where: the detection (appeared, confirmed) or the last prediction (lost, left).
  double u_px = 0.0;
  double v_px = 0.0;
  bool was_confirmed = false;  // for kLost / kLeft: the track had been confirmed
};

}  // namespace relay::conveyor

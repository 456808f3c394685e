#pragma once

// Parts followed across frames with stable ids: each track is predicted to the frame's time with
// its constant-velocity fit, detections are associated to predictions by one minimum-distance
// assignment within gates (Hungarian; one detection per track, one track per detection), unclaimed
// detections start tentative tracks, and tracks end when they are missed too long or leave the
// image.
#include <cstdint>
#include <optional>
#include <vector>

#include "relay/conveyor/input_error.hpp"
#include "relay/conveyor/part.hpp"
#include "relay/conveyor/track.hpp"
#include "relay/conveyor/track_event.hpp"

namespace relay::conveyor {

struct PartTrackerConfig {
  int image_width_px = 640;
  int image_height_px = 480;
  // Largest distance from a track's prediction to a detection it may take. Half a part side
  // (27 px at 640 x 480) keeps a neighbour's detection out, since two parts' centres are at least
  // a side apart when their blobs are separate.
  double gate_px = 14.0;
  // For a track seen once, whose velocity is only the belt's estimate (or the prior).
  double new_track_gate_px = 27.0;
  // The gate widens by this much per frame a track coasted, since the prediction drifts.
  double gate_growth_px_per_miss = 4.0;
  // Added to the gate for a detection touching the border: the centroid of what is still visible
  // of a part lags its centre by half the hidden width, up to half a side.
  double partial_gate_extra_px = 14.0;
  int confirm_hits = 3;
  // A track missed this many updates in a row is dropped (so drop_after_misses - 1 misses are
  // bridged with the same id).
  int drop_after_misses = 3;
  // Samples of the constant-velocity fit (the newest ones; non-partial ones once there are two).
  int velocity_window_samples = 10;
  // Oldest samples are dropped beyond this; a part crossing 640 px at the paper's 17 mm/s takes
  // about 28 s, 840 frames at 30 frames/s.
  int max_history_samples = 4096;
  // Velocity of a track seen once when no confirmed track gives the belt's (px/s).
  double prior_velocity_u_px_s = 0.0;
  double prior_velocity_v_px_s = 0.0;
  int border_margin_px = 1;  // as the detector's: a box this close to the edge touches it
};

struct TrackUpdate {
  std::vector<TrackEvent> events;  // appeared, confirmed, then lost / left
  // Per input detection, the id of the track that took it or was started from it.
  std::vector<std::uint64_t> detection_track_ids;
};

struct BeltVelocity {
  double u_px_s = 0.0;
  double v_px_s = 0.0;
  int tracks = 0;  // confirmed tracks it is the median of
};

class PartTracker {
 public:
  // Throws std::invalid_argument for inconsistent settings. `first_id` lets a tracker that
  // replaces another (e.g. for a new frame size) go on from the old one's next_id().
  explicit PartTracker(PartTrackerConfig config = {}, std::uint64_t first_id = 1);

  // Detections of one frame at time_s (seconds on any steady clock, strictly increasing).
  InputResult<TrackUpdate> update(double time_s, const std::vector<Part>& detections);

  // Current tracks (tentative and confirmed), by increasing id.
  const std::vector<Track>& tracks() const { return tracks_; }
  const Track* find(std::uint64_t id) const;
  // Median velocity of the confirmed tracks with a velocity fit; nothing without one.
  std::optional<BeltVelocity> belt_velocity() const;

  // Drops every track and the last time; ids keep counting, so none is ever reused.
  void reset();

  const PartTrackerConfig& config() const { return config_; }
  std::uint64_t next_id() const { return next_id_; }
  std::optional<double> last_time_s() const { return last_time_s_; }

 private:
  void predict(Track& track, double time_s, const std::optional<BeltVelocity>& belt) const;
  void refit(Track& track) const;
  double gate_for(const Track& track) const;
  bool leaving(const Track& track) const;

  PartTrackerConfig config_;
  std::vector<Track> tracks_;
  std::uint64_t next_id_ = 1;
  std::optional<double> last_time_s_;
};

}  // namespace relay::conveyor

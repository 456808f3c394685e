#include "relay/conveyor/part_tracker.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "assignment.hpp"

namespace relay::conveyor {
namespace {

std::string seconds_text(double time_s) {
  return std::to_string(time_s) + " s";
}

double median_of(std::vector<double> values) {
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
  return (lower + upper) / 2.0;
}

}  // namespace

PartTracker::PartTracker(PartTrackerConfig config, std::uint64_t first_id)
    : config_(config), next_id_(first_id) {
  if (first_id < 1) throw std::invalid_argument("PartTracker: ids start at 1 or later");
  if (config_.image_width_px < 1 || config_.image_height_px < 1) {
    throw std::invalid_argument("PartTracker: image size must be at least 1 x 1");
  }
  if (!(config_.gate_px > 0.0) || !(config_.new_track_gate_px > 0.0) ||
      !(config_.gate_growth_px_per_miss >= 0.0) || !(config_.partial_gate_extra_px >= 0.0)) {
    throw std::invalid_argument(
        "PartTracker: gates must be > 0, gate growth and partial extra >= 0");
  }
  if (config_.confirm_hits < 1 || config_.drop_after_misses < 1) {
    throw std::invalid_argument("PartTracker: confirm_hits and drop_after_misses must be >= 1");
  }
  if (config_.velocity_window_samples < 2 ||
      config_.max_history_samples < config_.velocity_window_samples) {
    throw std::invalid_argument(
        "PartTracker: need 2 <= velocity_window_samples <= max_history_samples");
  }
  if (!std::isfinite(config_.prior_velocity_u_px_s) ||
      !std::isfinite(config_.prior_velocity_v_px_s)) {
    throw std::invalid_argument("PartTracker: prior velocity must be finite");
  }
  if (config_.border_margin_px < 0) {
    throw std::invalid_argument("PartTracker: border_margin_px must be >= 0");
  }
}

void PartTracker::reset() {
  tracks_.clear();
  last_time_s_.reset();
}

const Track* PartTracker::find(std::uint64_t id) const {
  for (const Track& t : tracks_) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

std::optional<BeltVelocity> PartTracker::belt_velocity() const {
  std::vector<double> u, v;
  for (const Track& t : tracks_) {
    if (t.status != TrackStatus::kConfirmed || !t.velocity_fitted) continue;
    u.push_back(t.velocity_u_px_s);
    v.push_back(t.velocity_v_px_s);
  }
  if (u.empty()) return std::nullopt;
  return BeltVelocity{median_of(u), median_of(v), static_cast<int>(u.size())};
}

void PartTracker::predict(Track& track, double time_s,
                          const std::optional<BeltVelocity>& belt) const {
  if (!track.velocity_fitted) {
    // Every part rides the same belt, so a part seen once moves as the confirmed ones do.
    track.velocity_u_px_s = belt ? belt->u_px_s : config_.prior_velocity_u_px_s;
    track.velocity_v_px_s = belt ? belt->v_px_s : config_.prior_velocity_v_px_s;
  }
  const double dt_s = time_s - track.anchor_time_s;
  track.predicted_u_px = track.anchor_u_px + track.velocity_u_px_s * dt_s;
  track.predicted_v_px = track.anchor_v_px + track.velocity_v_px_s * dt_s;
}

void PartTracker::refit(Track& track) const {
  const auto window = static_cast<std::size_t>(config_.velocity_window_samples);
  // A partial sample's centroid moves at half the part's speed while the part enters or leaves,
  // so the fit takes whole sightings once there are two of them.
  const auto whole = std::count_if(track.history.begin(), track.history.end(),
                                   [](const TrackSample& s) { return !s.partial; });
  const bool whole_only = whole >= 2;
  std::vector<const TrackSample*> used;
  for (auto it = track.history.rbegin(); it != track.history.rend() && used.size() < window; ++it) {
    if (whole_only && it->partial) continue;
    used.push_back(&*it);
  }
  const TrackSample& last = track.history.back();
  if (used.size() < 2) {
    track.velocity_fitted = false;
    track.anchor_time_s = last.time_s;
    track.anchor_u_px = last.u_px;
    track.anchor_v_px = last.v_px;
    return;
  }
  const double n = static_cast<double>(used.size());
  double mean_t = 0.0, mean_u = 0.0, mean_v = 0.0;
  for (const TrackSample* s : used) {
    mean_t += s->time_s;
    mean_u += s->u_px;
    mean_v += s->v_px;
  }
  mean_t /= n;
  mean_u /= n;
  mean_v /= n;
  double stt = 0.0, stu = 0.0, stv = 0.0;
  for (const TrackSample* s : used) {
    const double dt = s->time_s - mean_t;
    stt += dt * dt;
    stu += dt * (s->u_px - mean_u);
    stv += dt * (s->v_px - mean_v);
  }
  // Times increase strictly, so two samples always span a positive interval.
  track.velocity_fitted = true;
  track.velocity_u_px_s = stu / stt;
  track.velocity_v_px_s = stv / stt;
  track.anchor_time_s = mean_t;
  track.anchor_u_px = mean_u;
  track.anchor_v_px = mean_v;
}

double PartTracker::gate_for(const Track& track) const {
  const double base = track.velocity_fitted ? config_.gate_px : config_.new_track_gate_px;
  return base + config_.gate_growth_px_per_miss * track.consecutive_misses;
}

bool PartTracker::leaving(const Track& track) const {
  const double w = config_.image_width_px;
  const double h = config_.image_height_px;
  if (track.predicted_u_px < 0.0 || track.predicted_u_px >= w || track.predicted_v_px < 0.0 ||
      track.predicted_v_px >= h) {
    return true;
  }
  const Part& p = track.last_part;
  if (!p.partial) return false;
  // Last seen cut by a border and moving towards it: it went out there. A part cut by the border
  // it came in through, and missed, is not leaving.
  const int m = config_.border_margin_px;
  return (p.box.u_px <= m && track.velocity_u_px_s < 0.0) ||
         (p.box.u_px + p.box.width_px >= config_.image_width_px - m &&
          track.velocity_u_px_s > 0.0) ||
         (p.box.v_px <= m && track.velocity_v_px_s < 0.0) ||
         (p.box.v_px + p.box.height_px >= config_.image_height_px - m &&
          track.velocity_v_px_s > 0.0);
}

InputResult<TrackUpdate> PartTracker::update(double time_s, const std::vector<Part>& detections) {
  if (!std::isfinite(time_s)) {
    return Unexpected(
        InputError{InputErrorCode::kTimeNotFinite, "tracker update at a time that is not finite"});
  }
  if (last_time_s_ && !(time_s > *last_time_s_)) {
    return Unexpected(
        InputError{InputErrorCode::kTimeNotIncreasing, "tracker update at " + seconds_text(time_s) +
                                                           " is not after the previous one at " +
                                                           seconds_text(*last_time_s_)});
  }
  const std::optional<BeltVelocity> belt = belt_velocity();
  for (Track& t : tracks_) predict(t, time_s, belt);

  // One assignment for the whole frame, the one with the most pairs inside their gates and the
  // least total distance among those: taking pairs greedily by distance can let one track take
  // the detection that was the only one inside another's gate.
  const std::size_t rows = tracks_.size();
  const std::size_t cols = detections.size();
  std::vector<double> cost(rows * cols, 0.0);
  std::vector<bool> gated(rows * cols, false);
  double outside_cost = 1.0;
  for (std::size_t ti = 0; ti < rows; ++ti) {
    const Track& t = tracks_[ti];
    const double gate = gate_for(t);
    for (std::size_t di = 0; di < cols; ++di) {
      const Part& d = detections[di];
      const double distance = std::hypot(d.u_px - t.predicted_u_px, d.v_px - t.predicted_v_px);
      const std::size_t k = ti * cols + di;
      cost[k] = distance;
      gated[k] = distance <= gate + (d.partial ? config_.partial_gate_extra_px : 0.0);
      if (gated[k]) outside_cost += distance;
    }
  }
  // Costlier than all gated pairs together, so that no assignment trades a gated pair for
  // distance.
  for (std::size_t k = 0; k < cost.size(); ++k) {
    if (!gated[k]) cost[k] = outside_cost;
  }
  std::vector<int> track_detection = assign_min_cost(cost, rows, cols);
  std::vector<bool> detection_taken(cols, false);
  for (std::size_t ti = 0; ti < rows; ++ti) {
    const int di = track_detection[ti];
    if (di < 0) continue;
    if (!gated[ti * cols + static_cast<std::size_t>(di)]) {
      track_detection[ti] = -1;
      continue;
    }
    detection_taken[static_cast<std::size_t>(di)] = true;
  }

  TrackUpdate out;
  out.detection_track_ids.assign(detections.size(), 0);
  std::vector<TrackEvent> appeared, confirmed, ended;
  std::vector<Track> kept;
  kept.reserve(tracks_.size() + detections.size());
  for (std::size_t ti = 0; ti < tracks_.size(); ++ti) {
    Track& t = tracks_[ti];
    const int di = track_detection[ti];
    if (di >= 0) {
      const Part& d = detections[static_cast<std::size_t>(di)];
      t.history.push_back({time_s, d.u_px, d.v_px, d.partial});
      if (t.history.size() > static_cast<std::size_t>(config_.max_history_samples)) {
        t.history.erase(t.history.begin());
      }
      t.last_part = d;
      ++t.hits;
      t.consecutive_misses = 0;
      refit(t);
      predict(t, time_s, belt);
      out.detection_track_ids[static_cast<std::size_t>(di)] = t.id;
      if (t.status == TrackStatus::kTentative && t.hits >= config_.confirm_hits) {
        t.status = TrackStatus::kConfirmed;
        confirmed.push_back({TrackEventKind::kConfirmed, t.id, time_s, d.u_px, d.v_px, true});
      }
      kept.push_back(std::move(t));
      continue;
    }
    ++t.consecutive_misses;
    const bool was_confirmed = t.status == TrackStatus::kConfirmed;
    if (leaving(t)) {
      ended.push_back(
          {TrackEventKind::kLeft, t.id, time_s, t.predicted_u_px, t.predicted_v_px, was_confirmed});
    } else if (t.consecutive_misses >= config_.drop_after_misses) {
      ended.push_back(
          {TrackEventKind::kLost, t.id, time_s, t.predicted_u_px, t.predicted_v_px, was_confirmed});
    } else {
      kept.push_back(std::move(t));
    }
  }
  for (std::size_t di = 0; di < detections.size(); ++di) {
    if (detection_taken[di]) continue;
    const Part& d = detections[di];
    Track t;
    t.id = next_id_++;
    t.hits = 1;
    t.history.push_back({time_s, d.u_px, d.v_px, d.partial});
    t.last_part = d;
    refit(t);
    predict(t, time_s, belt);
    out.detection_track_ids[di] = t.id;
    appeared.push_back({TrackEventKind::kAppeared, t.id, time_s, d.u_px, d.v_px, false});
    if (config_.confirm_hits <= 1) {
      t.status = TrackStatus::kConfirmed;
      confirmed.push_back({TrackEventKind::kConfirmed, t.id, time_s, d.u_px, d.v_px, true});
    }
    kept.push_back(std::move(t));
  }
  tracks_ = std::move(kept);
  last_time_s_ = time_s;

  out.events = std::move(appeared);
  out.events.insert(out.events.end(), confirmed.begin(), confirmed.end());
  out.events.insert(out.events.end(), ended.begin(), ended.end());
  for (const TrackEvent& e : out.events) {
    spdlog::debug("conveyor tracker: track {} {} at ({:.1f}, {:.1f}) px, t = {:.3f} s", e.track_id,
                  to_string(e.kind), e.u_px, e.v_px, e.time_s);
  }
  return out;
}

}  // namespace relay::conveyor

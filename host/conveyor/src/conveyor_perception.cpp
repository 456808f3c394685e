#include "relay/conveyor/conveyor_perception.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace relay::conveyor {
namespace {

PartTrackerConfig scaled_tracker_config(PartTrackerConfig c, cv::Size frame, double scale,
                                        int border_margin_px) {
  c.image_width_px = frame.width;
  c.image_height_px = frame.height;
  c.gate_px *= scale;
  c.new_track_gate_px *= scale;
  c.gate_growth_px_per_miss *= scale;
  c.partial_gate_extra_px *= scale;
  c.prior_velocity_u_px_s *= scale;
  c.prior_velocity_v_px_s *= scale;
  // "Touching the border" must mean the same to the tracker as to the detector.
  c.border_margin_px = border_margin_px;
  return c;
}

}  // namespace

ConveyorPerception::ConveyorPerception(ConveyorPerceptionConfig config)
    : config_(std::move(config)), detector_(config_.detector), tracker_(config_.tracker) {
  if (config_.warmup_frames < 0) {
    throw std::invalid_argument("ConveyorPerception: warmup_frames must be >= 0");
  }
}

const std::vector<Track>& ConveyorPerception::tracks() const {
  return tracker_.tracks();
}

std::optional<BeltVelocity> ConveyorPerception::belt_velocity() const {
  return tracker_.belt_velocity();
}

void ConveyorPerception::reset() {
  detector_.reset();
  tracker_ = PartTracker(config_.tracker, tracker_.next_id());
  started_ = false;
  frames_ = 0;
  last_time_s_.reset();
}

InputResult<PerceptionFrame> ConveyorPerception::process(const cv::Mat& frame, double time_s) {
  // The time is checked before the frame reaches the background model, so that a refused frame
  // leaves no trace in it.
  if (!std::isfinite(time_s)) {
    return Unexpected(InputError{InputErrorCode::kTimeNotFinite, "frame time stamp is not finite"});
  }
  if (last_time_s_ && !(time_s > *last_time_s_)) {
    return Unexpected(InputError{InputErrorCode::kTimeNotIncreasing,
                                 "frame at " + std::to_string(time_s) +
                                     " s is not after the previous frame at " +
                                     std::to_string(*last_time_s_) + " s"});
  }
  InputResult<PartDetection> detection = detector_.detect(frame);
  if (!detection) return Unexpected(detection.error());
  if (!started_) {
    tracker_ = PartTracker(
        scaled_tracker_config(config_.tracker, detector_.frame_size(), detector_.frame_scale(),
                              config_.detector.border_margin_px),
        tracker_.next_id());
    started_ = true;
  }

  PerceptionFrame out;
  out.frame_index = frames_;
  out.time_s = time_s;
  out.warming_up = frames_ < static_cast<std::uint64_t>(config_.warmup_frames);
  out.parts = std::move(detection->parts);
  out.part_track_ids.assign(out.parts.size(), 0);
  out.foreground_mask = std::move(detection->foreground_mask);
  out.gmm_ms = detection->gmm_ms;
  out.regions_ms = detection->regions_ms;

  if (!out.warming_up) {
    const auto t0 = std::chrono::steady_clock::now();
    // Merged and irregular blobs are not one part: their centroid would pull a track between
    // the parts, so those tracks coast through the frame instead.
    std::vector<Part> trackable;
    std::vector<std::size_t> trackable_index;
    for (std::size_t i = 0; i < out.parts.size(); ++i) {
      if (out.parts[i].shape != PartShape::kPart) continue;
      trackable.push_back(out.parts[i]);
      trackable_index.push_back(i);
    }
    InputResult<TrackUpdate> update = tracker_.update(time_s, trackable);
    if (!update) return Unexpected(update.error());
    for (std::size_t k = 0; k < trackable_index.size(); ++k) {
      out.part_track_ids[trackable_index[k]] = update->detection_track_ids[k];
    }
    out.events = std::move(update->events);
    out.tracking_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  ++frames_;
  last_time_s_ = time_s;
  return out;
}

}  // namespace relay::conveyor

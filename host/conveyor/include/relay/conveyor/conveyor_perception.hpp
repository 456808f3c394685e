#pragma once

// The conveyor cell's perception on the host: a frame and its time in; the parts found, the
// tracks with stable ids and what happened to them out, with the cost of each step. The cell's
// geometry (pixels to millimetres, belt speed, interception) consumes this in pixels and seconds.
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "relay/conveyor/input_error.hpp"
#include "relay/conveyor/part.hpp"
#include "relay/conveyor/part_detector.hpp"
#include "relay/conveyor/part_tracker.hpp"
#include "relay/conveyor/track.hpp"
#include "relay/conveyor/track_event.hpp"

namespace relay::conveyor {

struct ConveyorPerceptionConfig {
  PartDetectorConfig detector;
  // Pixel settings (gates, margins) are at detector.reference_width_px and are scaled to the
  // frame like the part size; the image size is taken from the first frame.
  PartTrackerConfig tracker;
  // Frames that only teach the background model (the paper's reference frame without parts):
  // their detections are not tracked, since the model calls everything foreground at first.
  int warmup_frames = 20;
};

struct PerceptionFrame {
  std::uint64_t frame_index = 0;  // frames accepted in this run, from 0
  double time_s = 0.0;
  bool warming_up = false;
  std::vector<Part> parts;  // every kept blob, flagged ones included
  // Per part: its track's id; 0 for a part not tracked (merged, irregular, warm-up).
  std::vector<std::uint64_t> part_track_ids;
  std::vector<TrackEvent> events;
  cv::Mat foreground_mask;
  // Steady-clock costs of this frame.
  double gmm_ms = 0.0;      // MotionDetector: blur, mixture model, morphology, labelling
  double regions_ms = 0.0;  // region properties of the blobs
  double tracking_ms = 0.0;
};

class ConveyorPerception {
 public:
  // Throws std::invalid_argument for inconsistent settings.
  explicit ConveyorPerception(ConveyorPerceptionConfig config = {});

  // time_s: capture time on a steady clock, strictly increasing. On an error nothing changes:
  // the frame did not reach the background model or the tracker.
  InputResult<PerceptionFrame> process(const cv::Mat& frame, double time_s);

  const std::vector<Track>& tracks() const;
  std::optional<BeltVelocity> belt_velocity() const;
  const PartDetector& detector() const { return detector_; }

  // A new run (new background, new frame size, times from anywhere); ids are never reused.
  void reset();

 private:
  ConveyorPerceptionConfig config_;
  PartDetector detector_;
  PartTracker tracker_;
  bool started_ = false;
  std::uint64_t frames_ = 0;
  std::optional<double> last_time_s_;
};

}  // namespace relay::conveyor

#pragma once

// The per-frame host perception chain: GMM moving-target detection, template recognition with
// the window of attention, dynamic obstacles from successive background images, and the grasp
// bin. Results go to a DetectionSink without ever waiting on it.
#include <chrono>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "relay/perception/attention_tracker.hpp"
#include "relay/perception/detection.hpp"
#include "relay/perception/detection_sink.hpp"
#include "relay/perception/dynamic_obstacle_detector.hpp"
#include "relay/perception/frame_source.hpp"
#include "relay/perception/grasp_bin_selector.hpp"
#include "relay/perception/motion_detector.hpp"
#include "relay/perception/target_recognizer.hpp"

namespace relay::perception {

struct PipelineConfig {
  // The background model runs at half resolution (MotionDetectorConfig::model_downscale): it is
  // the costliest stage at full size and blobs need no finer mask.
  MotionDetectorConfig motion = [] {
    MotionDetectorConfig m;
    m.model_downscale = 2;
    return m;
  }();
  RecognizerConfig recognizer{};
  AttentionConfig attention{};
  ObstacleConfig obstacles{};
  bool detect_motion = true;
  // Without a window, search the GMM foreground region first (grasping paper Table 1 case b).
  // Off by default: a target standing still fades into the GMM background.
  bool search_motion_region = false;
  bool detect_obstacles = true;
  bool select_grasp = true;
  int grasp_bins = 3;
  // Write an overlay PNG every this many frames into overlay_dir (0 = never).
  int overlay_every_n_frames = 0;
  std::string overlay_dir;
};

struct FrameReport {
  std::uint64_t frame_seq = 0;
  std::chrono::system_clock::time_point time{};
  std::optional<MotionResult> motion;
  TrackResult track;
  std::optional<ObstacleResult> obstacles;
  std::optional<GraspChoice> grasp;
  std::vector<Detection> detections;
  int dropped_detections = 0;  // refused by the sink
  double elapsed_ms = 0.0;
};

class PerceptionPipeline {
 public:
  // sink may be null (reports only). Throws std::invalid_argument like TargetRecognizer.
  PerceptionPipeline(const cv::Mat& template_image, PipelineConfig config = {},
                     DetectionSink* sink = nullptr, cv::Ptr<cv::Feature2D> features = nullptr);
  // The tracker refers to the recognizer member: the pipeline stays where it was built.
  PerceptionPipeline(const PerceptionPipeline&) = delete;
  PerceptionPipeline& operator=(const PerceptionPipeline&) = delete;

  FrameReport process(const cv::Mat& frame, std::uint64_t frame_seq,
                      std::chrono::system_clock::time_point time);

  // Processes up to max_frames frames (0 = until the source ends); returns frames processed.
  std::size_t run(FrameSource& source, std::size_t max_frames = 0);

  const TargetRecognizer& recognizer() const { return recognizer_; }
  const AttentionTracker& tracker() const { return tracker_; }
  const PipelineConfig& config() const { return config_; }

 private:
  void publish(FrameReport& report);

  PipelineConfig config_;
  DetectionSink* sink_;
  TargetRecognizer recognizer_;
  AttentionTracker tracker_;
  MotionDetector motion_;
  DynamicObstacleDetector obstacles_;
  GraspBinSelector grasp_;
};

}  // namespace relay::perception

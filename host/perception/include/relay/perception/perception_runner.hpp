#pragma once

// Runs a FrameSource through a PerceptionPipeline on its own thread. Consumers never slow it down:
// the latest TargetObservation is published under a lock held only for a copy, detections go to a
// DetectionSink (which must not block either), and readers wait on their own side.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>

#include "relay/perception/detection_sink.hpp"
#include "relay/perception/frame_source.hpp"
#include "relay/perception/perception_pipeline.hpp"
#include "relay/perception/target_geometry.hpp"
#include "relay/perception/target_observation.hpp"

namespace relay::perception {

struct RunnerConfig {
  PipelineConfig pipeline{};
  TargetGeometryConfig geometry{};
  // At most this many frames per second; 0 = as fast as the source delivers (a device paces
  // itself, a file or the synthesizer then runs flat out).
  double max_rate_hz = 0.0;
  std::size_t max_frames = 0;  // 0 = until the source ends or stop()
  // Registered depth image (CV_16UC1 mm) for a frame sequence number, or an empty Mat. Called on
  // the runner thread. Unset: ranges come from the template size only.
  std::function<cv::Mat(std::uint64_t frame_seq)> depth_for_frame;
};

struct PublishedObservation {
  std::uint64_t sequence = 0;  // 1 for the first frame processed, +1 per frame
  TargetObservation observation;
};

struct RunnerStats {
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_recognized = 0;
  std::uint64_t detections_dropped = 0;  // refused by the sink
  double fps = 0.0;                      // frames processed per second since start()
  double mean_process_ms = 0.0;          // pipeline + geometry per frame
};

class PerceptionRunner {
 public:
  // Builds the pipeline (throws std::invalid_argument like PerceptionPipeline and TargetGeometry,
  // std::invalid_argument for a null source or a negative rate). sink may be null.
  PerceptionRunner(std::unique_ptr<FrameSource> source, const cv::Mat& template_image,
                   RunnerConfig config = {}, DetectionSink* sink = nullptr,
                   cv::Ptr<cv::Feature2D> features = nullptr);
  ~PerceptionRunner();  // stop()
  PerceptionRunner(const PerceptionRunner&) = delete;
  PerceptionRunner& operator=(const PerceptionRunner&) = delete;

  // Starts the thread once; a second start() throws std::logic_error (the source is consumed).
  void start();
  // Asks the thread to end after the current frame and joins it. Idempotent. A device read that
  // blocks delays the join until the driver returns a frame or fails.
  void stop();

  // True from start() until the thread has ended (source exhausted, max_frames, stop, error).
  bool running() const;
  // Waits (on the caller's side only) until the thread has ended; false on timeout.
  bool wait_finished(std::chrono::milliseconds timeout) const;

  std::optional<PublishedObservation> latest() const;
  // The first observation with a sequence above `after`; nothing on timeout or when the thread
  // ended without publishing one.
  std::optional<PublishedObservation> wait_for_newer(std::uint64_t after,
                                                     std::chrono::milliseconds timeout) const;

  RunnerStats stats() const;
  // Why the thread ended early (an exception from the source or pipeline); empty otherwise.
  std::string error() const;

  const PerceptionPipeline& pipeline() const { return *pipeline_; }
  const TargetGeometry& geometry() const { return geometry_; }

 private:
  void run();
  bool wait_rate_slot(std::chrono::steady_clock::time_point& next_due);

  std::unique_ptr<FrameSource> source_;
  RunnerConfig config_;
  std::unique_ptr<PerceptionPipeline> pipeline_;
  TargetGeometry geometry_;

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::optional<PublishedObservation> latest_;
  RunnerStats stats_;
  double total_process_ms_ = 0.0;
  std::chrono::steady_clock::time_point started_at_{};
  bool started_ = false;
  bool finished_ = false;
  bool stop_requested_ = false;
  std::string error_;
  std::thread thread_;
};

}  // namespace relay::perception

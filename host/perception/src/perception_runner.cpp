#include "relay/perception/perception_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

namespace relay::perception {

PerceptionRunner::PerceptionRunner(std::unique_ptr<FrameSource> source,
                                   const cv::Mat& template_image, RunnerConfig config,
                                   DetectionSink* sink, cv::Ptr<cv::Feature2D> features)
    : source_(std::move(source)),
      config_(std::move(config)),
      pipeline_(std::make_unique<PerceptionPipeline>(template_image, config_.pipeline, sink,
                                                     std::move(features))),
      geometry_(pipeline_->recognizer().template_size(), config_.geometry) {
  if (!source_) throw std::invalid_argument("PerceptionRunner: null frame source");
  if (!(config_.max_rate_hz >= 0.0)) {
    throw std::invalid_argument("PerceptionRunner: max_rate_hz must be >= 0, got " +
                                std::to_string(config_.max_rate_hz));
  }
}

PerceptionRunner::~PerceptionRunner() {
  stop();
}

void PerceptionRunner::start() {
  {
    std::lock_guard lock(mutex_);
    if (started_) throw std::logic_error("PerceptionRunner: start() called twice");
    started_ = true;
    started_at_ = std::chrono::steady_clock::now();
  }
  spdlog::info("perception runner: started on {}", source_->describe());
  // spdlog makes its registry on first use behind a static guard whose fast path is inside the
  // uninstrumented libspdlog; made here, before the thread exists, the thread's first log is
  // ordered after it for ThreadSanitizer as it already is for the hardware.
  spdlog::default_logger_raw();
  thread_ = std::thread([this] { run(); });
}

void PerceptionRunner::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool PerceptionRunner::running() const {
  std::lock_guard lock(mutex_);
  return started_ && !finished_;
}

bool PerceptionRunner::wait_finished(std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [this] { return finished_ || !started_; }) && finished_;
}

std::optional<PublishedObservation> PerceptionRunner::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

std::optional<PublishedObservation> PerceptionRunner::wait_for_newer(
    std::uint64_t after, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout,
                    [&] { return finished_ || (latest_ && latest_->sequence > after); });
  if (latest_ && latest_->sequence > after) return latest_;
  return std::nullopt;
}

RunnerStats PerceptionRunner::stats() const {
  std::lock_guard lock(mutex_);
  RunnerStats out = stats_;
  if (started_) {
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_at_).count();
    // While running, the rate so far; once finished, stats_.fps was frozen at the end.
    if (!finished_ && elapsed_s > 0.0) {
      out.fps = static_cast<double>(out.frames_processed) / elapsed_s;
    }
  }
  return out;
}

std::string PerceptionRunner::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

bool PerceptionRunner::wait_rate_slot(std::chrono::steady_clock::time_point& next_due) {
  std::unique_lock lock(mutex_);
  if (config_.max_rate_hz > 0.0) {
    changed_.wait_until(lock, next_due, [this] { return stop_requested_; });
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.max_rate_hz));
    // After a slow frame, do not burst to catch up: the newest frame is what matters.
    next_due = std::max(next_due + period, std::chrono::steady_clock::now());
  }
  return !stop_requested_;
}

void PerceptionRunner::run() {
  cv::Mat frame;
  auto next_due = std::chrono::steady_clock::now();
  std::string failure;
  try {
    while ((config_.max_frames == 0 || stats_.frames_processed < config_.max_frames) &&
           wait_rate_slot(next_due)) {
      if (!source_->read(frame)) {
        spdlog::info("perception runner: {} ended", source_->describe());
        break;
      }
      const auto began = std::chrono::steady_clock::now();
      const std::uint64_t seq = source_->frame_seq();
      const auto time = source_->timestamp();
      const FrameReport report = pipeline_->process(frame, seq, time);
      const cv::Mat depth = config_.depth_for_frame ? config_.depth_for_frame(seq) : cv::Mat();
      TargetObservation observation = geometry_.observe(report.track.recognition, seq, time, depth);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - began)
              .count();
      {
        std::lock_guard lock(mutex_);
        ++stats_.frames_processed;
        if (observation.recognized) ++stats_.frames_recognized;
        stats_.detections_dropped += static_cast<std::uint64_t>(report.dropped_detections);
        total_process_ms_ += ms;
        stats_.mean_process_ms = total_process_ms_ / static_cast<double>(stats_.frames_processed);
        latest_ = PublishedObservation{stats_.frames_processed, std::move(observation)};
      }
      changed_.notify_all();
    }
  } catch (const std::exception& e) {
    failure = e.what();
    spdlog::error("perception runner: stopped on {}: {}", source_->describe(), failure);
  }
  {
    std::lock_guard lock(mutex_);
    finished_ = true;
    error_ = std::move(failure);
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_at_).count();
    stats_.fps = elapsed_s > 0.0 ? static_cast<double>(stats_.frames_processed) / elapsed_s : 0.0;
  }
  changed_.notify_all();
}

}  // namespace relay::perception

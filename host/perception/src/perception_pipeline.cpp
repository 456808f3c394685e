#include "relay/perception/perception_pipeline.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "relay/perception/overlay.hpp"

namespace relay::perception {
namespace {

std::array<PointPx, 4> to_px(const std::array<cv::Point2f, 4>& corners) {
  std::array<PointPx, 4> out{};
  for (int i = 0; i < 4; ++i) out[i] = PointPx{corners[i].x, corners[i].y};
  return out;
}

std::array<PointPx, 4> box_corners(const cv::Rect& r) {
  const float x0 = static_cast<float>(r.x), y0 = static_cast<float>(r.y);
  const float x1 = static_cast<float>(r.x + r.width), y1 = static_cast<float>(r.y + r.height);
  return {PointPx{x0, y0}, PointPx{x1, y0}, PointPx{x1, y1}, PointPx{x0, y1}};
}

Detection blob_detection(const MotionBlob& blob, DetectionKind kind, std::uint64_t seq,
                         std::chrono::system_clock::time_point time) {
  Detection d;
  d.frame_seq = seq;
  d.time = time;
  d.kind = kind;
  d.x_px = blob.box.x;
  d.y_px = blob.box.y;
  d.w_px = blob.box.width;
  d.h_px = blob.box.height;
  d.corners = box_corners(blob.box);
  d.score = blob.box.area() > 0 ? static_cast<float>(blob.area_px) / blob.box.area() : 0.f;
  return d;
}

}  // namespace

PerceptionPipeline::PerceptionPipeline(const cv::Mat& template_image, PipelineConfig config,
                                       DetectionSink* sink, cv::Ptr<cv::Feature2D> features)
    : config_(std::move(config)),
      sink_(sink),
      recognizer_(template_image, config_.recognizer, std::move(features)),
      tracker_(recognizer_, config_.attention),
      motion_(config_.motion),
      obstacles_(config_.obstacles),
      grasp_(recognizer_.template_size(), recognizer_.template_features().keypoints,
             config_.grasp_bins) {
  if (config_.overlay_every_n_frames > 0) {
    if (config_.overlay_dir.empty()) {
      throw std::invalid_argument("PerceptionPipeline: overlay_every_n_frames needs overlay_dir");
    }
    std::filesystem::create_directories(config_.overlay_dir);
  }
}

FrameReport PerceptionPipeline::process(const cv::Mat& frame, std::uint64_t frame_seq,
                                        std::chrono::system_clock::time_point time) {
  const auto started = std::chrono::steady_clock::now();
  FrameReport report;
  report.frame_seq = frame_seq;
  report.time = time;
  if (frame.empty()) {
    report.track.recognition.reject_reason = "empty frame";
    return report;
  }
  if (config_.detect_motion) report.motion = motion_.apply(frame);
  const cv::Mat region =
      (config_.search_motion_region && report.motion) ? report.motion->foreground_mask : cv::Mat();
  report.track = tracker_.update(frame, region);
  if (config_.detect_obstacles) report.obstacles = obstacles_.update(frame, tracker_.window());
  if (config_.select_grasp) report.grasp = grasp_.select(report.track.recognition);
  publish(report);
  report.elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  if (config_.overlay_every_n_frames > 0 &&
      frame_seq % static_cast<std::uint64_t>(config_.overlay_every_n_frames) == 0) {
    char name[64];
    std::snprintf(name, sizeof(name), "overlay_%06llu.png",
                  static_cast<unsigned long long>(frame_seq));
    try {
      write_overlay_png((std::filesystem::path(config_.overlay_dir) / name).string(), frame,
                        report);
    } catch (const std::exception& e) {
      // An overlay is a debugging aid; losing one must not stop perception.
      spdlog::warn("perception: overlay for frame {} not written: {}", frame_seq, e.what());
    }
  }
  return report;
}

void PerceptionPipeline::publish(FrameReport& report) {
  const std::uint64_t seq = report.frame_seq;
  if (report.motion) {
    for (const MotionBlob& b : report.motion->blobs) {
      report.detections.push_back(blob_detection(b, DetectionKind::kMoving, seq, report.time));
    }
  }
  const Recognition& r = report.track.recognition;
  if (r.recognized) {
    Detection d;
    d.frame_seq = seq;
    d.time = report.time;
    d.kind = DetectionKind::kTarget;
    d.x_px = r.window.x;
    d.y_px = r.window.y;
    d.w_px = r.window.width;
    d.h_px = r.window.height;
    d.corners = to_px(r.corners);
    d.score = static_cast<float>(r.inlier_share());
    d.inliers = r.inliers;
    report.detections.push_back(d);
  }
  if (report.obstacles) {
    for (const MotionBlob& b : report.obstacles->obstacles) {
      report.detections.push_back(blob_detection(b, DetectionKind::kObstacle, seq, report.time));
    }
  }
  if (report.grasp && report.grasp->best >= 0) {
    const GraspBin& bin = report.grasp->bins[report.grasp->best];
    const std::vector<cv::Point2f> quad(bin.corners.begin(), bin.corners.end());
    const cv::Rect box = cv::boundingRect(quad);
    Detection d;
    d.frame_seq = seq;
    d.time = report.time;
    d.kind = DetectionKind::kGrasp;
    d.x_px = box.x;
    d.y_px = box.y;
    d.w_px = box.width;
    d.h_px = box.height;
    d.corners = to_px(bin.corners);
    d.score = static_cast<float>(bin.ratio);
    d.inliers = bin.inliers;
    report.detections.push_back(d);
  }
  if (sink_ == nullptr) return;
  for (const Detection& d : report.detections) {
    if (!sink_->offer(d)) ++report.dropped_detections;
  }
}

std::size_t PerceptionPipeline::run(FrameSource& source, std::size_t max_frames) {
  std::size_t n = 0;
  cv::Mat frame;
  while ((max_frames == 0 || n < max_frames) && source.read(frame)) {
    process(frame, source.frame_seq(), source.timestamp());
    ++n;
  }
  return n;
}

}  // namespace relay::perception

#pragma once

// Ground-truth scenes for tests and benchmarks: a template image rendered under a known,
// animated homography into a textured background, with moving distractor shapes, a slow global
// illumination change, sensor noise and optional occluders glued onto the target. Every frame is
// a pure function of (config, template, frame index), so runs are reproducible and frames can be
// rendered in any order.
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "relay/perception/frame_source.hpp"

namespace relay::perception {

struct SceneConfig {
  cv::Size frame_size{640, 480};
  std::uint64_t seed = 1;
  int distractor_count = 3;
  double noise_sigma = 3.0;              // gray levels
  double illumination_amplitude = 0.08;  // relative gain swing
  int illumination_period_frames = 300;
  double target_scale = 0.8;  // template px to frame px
  // Target drift: circle of this radius around the frame center, plus rotation and scale swing.
  double target_motion_px = 25.0;
  double target_rotation_deg = 12.0;
  double target_scale_swing = 0.08;
  double target_perspective = 0.0003;
  int target_period_frames = 150;
  // Rectangles in template pixels covered by clutter that moves with the target (occlusion).
  std::vector<cv::Rect2f> occluders;
};

struct SyntheticFrame {
  cv::Mat image;                       // CV_8UC3
  cv::Matx33d homography;              // template px -> frame px
  std::array<cv::Point2f, 4> corners;  // template corners tl, tr, br, bl in the frame
  // CV_8U 255 where a moving thing is: the shapes, and the target unless all of its animation
  // amplitudes are zero.
  cv::Mat foreground_mask;
  cv::Mat target_mask;                     // CV_8U 255 where the target is
  std::vector<cv::Rect> distractor_boxes;  // bounding boxes of the moving shapes
};

class SceneSynthesizer {
 public:
  // Throws std::invalid_argument for an empty template or a frame size below 64 x 64.
  SceneSynthesizer(const cv::Mat& template_image, SceneConfig config);

  SyntheticFrame render(int frame_index) const;
  cv::Matx33d homography(int frame_index) const;

  const cv::Mat& background() const { return background_; }
  const cv::Mat& template_image() const { return template_; }
  const SceneConfig& config() const { return config_; }

 private:
  struct Distractor {
    int shape;  // 0 circle, 1 rectangle, 2 ellipse
    cv::Size2f size;
    cv::Point2f start;
    cv::Point2f velocity;  // px per frame
    cv::Scalar color;
  };

  SceneConfig config_;
  cv::Mat template_;    // CV_8UC3, occluders already painted in
  cv::Mat background_;  // CV_8UC3
  std::vector<Distractor> distractors_;
};

// Frames of a SceneSynthesizer as a FrameSource; last() gives the ground truth of the last read.
class SyntheticFrameSource final : public FrameSource {
 public:
  SyntheticFrameSource(const SceneSynthesizer& synthesizer, int frame_count, double fps = 30.0);

  bool read(cv::Mat& frame) override;
  std::uint64_t frame_seq() const override { return seq_; }
  std::chrono::system_clock::time_point timestamp() const override { return stamp_; }
  double stream_time_s() const override { return static_cast<double>(seq_) / fps_; }
  std::string describe() const override { return "synthetic"; }

  const SyntheticFrame& last() const { return last_; }

 private:
  const SceneSynthesizer& synthesizer_;
  int frame_count_;
  double fps_;
  int next_ = 0;
  std::uint64_t seq_ = 0;
  std::chrono::system_clock::time_point stamp_{};
  SyntheticFrame last_;
};

}  // namespace relay::perception

#pragma once

// Dynamic obstacles (grasping paper, section 3.2): the difference of two successive background
// images (frames with the window of attention removed), thresholded and grouped into blobs. Pixels
// inside either window are ignored, so the target's own motion is never an obstacle.
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "relay/perception/motion_detector.hpp"

namespace relay::perception {

struct ObstacleConfig {
  double blur_sigma = 1.0;
  int difference_threshold = 25;  // gray levels
  int open_kernel_px = 3;
  int close_kernel_px = 9;
  int min_area_px = 150;
  int max_area_px = 640 * 480;
  int window_guard_px = 6;  // extra pixels around the window treated as unknown
};

struct ObstacleResult {
  cv::Mat difference_mask;  // CV_8U, 255 = changed between successive background images
  std::vector<MotionBlob> obstacles;
  bool has_previous = false;  // false on the first frame (nothing to compare with)
};

class DynamicObstacleDetector {
 public:
  explicit DynamicObstacleDetector(ObstacleConfig config = {});

  ObstacleResult update(const cv::Mat& frame, const std::optional<cv::Rect>& window);
  void reset();

  // Gray background image of the last update (window set to zero).
  const cv::Mat& background() const { return previous_background_; }

 private:
  ObstacleConfig config_;
  cv::Mat open_kernel_;
  cv::Mat close_kernel_;
  cv::Mat previous_background_;
  cv::Mat previous_valid_;
};

}  // namespace relay::perception

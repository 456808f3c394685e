#include "relay/perception/dynamic_obstacle_detector.hpp"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "relay/perception/attention_tracker.hpp"

namespace relay::perception {

DynamicObstacleDetector::DynamicObstacleDetector(ObstacleConfig config) : config_(config) {
  if (config_.difference_threshold < 0 || config_.difference_threshold > 255) {
    throw std::invalid_argument("DynamicObstacleDetector: difference_threshold not in [0, 255]");
  }
  if (config_.min_area_px < 0 || config_.max_area_px < config_.min_area_px) {
    throw std::invalid_argument("DynamicObstacleDetector: need 0 <= min_area_px <= max_area_px");
  }
  if (config_.open_kernel_px > 1) {
    open_kernel_ = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(config_.open_kernel_px, config_.open_kernel_px));
  }
  if (config_.close_kernel_px > 1) {
    close_kernel_ = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(config_.close_kernel_px, config_.close_kernel_px));
  }
}

void DynamicObstacleDetector::reset() {
  previous_background_.release();
  previous_valid_.release();
}

ObstacleResult DynamicObstacleDetector::update(const cv::Mat& frame,
                                               const std::optional<cv::Rect>& window) {
  if (frame.empty()) throw std::invalid_argument("DynamicObstacleDetector: empty frame");
  if (frame.depth() != CV_8U) {
    throw std::invalid_argument("DynamicObstacleDetector: frame must be 8-bit");
  }
  cv::Mat gray;
  if (frame.channels() == 3) {
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, gray, cv::COLOR_BGRA2GRAY);
  } else {
    gray = frame;
  }
  if (config_.blur_sigma > 0.0) cv::GaussianBlur(gray, gray, cv::Size(0, 0), config_.blur_sigma);
  std::optional<cv::Rect> guarded;
  if (window) {
    const int g = config_.window_guard_px;
    guarded = cv::Rect(window->x - g, window->y - g, window->width + 2 * g, window->height + 2 * g);
  }
  cv::Mat valid;
  cv::Mat background = background_image(gray, guarded, &valid);

  ObstacleResult result;
  if (!previous_background_.empty() && previous_background_.size() != background.size()) {
    reset();  // a new stream geometry: start over rather than compare unrelated images
  }
  if (previous_background_.empty()) {
    result.difference_mask = cv::Mat::zeros(background.size(), CV_8U);
  } else {
    result.has_previous = true;
    cv::Mat diff;
    cv::absdiff(background, previous_background_, diff);
    cv::threshold(diff, result.difference_mask, config_.difference_threshold, 255,
                  cv::THRESH_BINARY);
    result.difference_mask &= valid;
    result.difference_mask &= previous_valid_;
    if (!open_kernel_.empty()) {
      cv::morphologyEx(result.difference_mask, result.difference_mask, cv::MORPH_OPEN,
                       open_kernel_);
    }
    if (!close_kernel_.empty()) {
      cv::morphologyEx(result.difference_mask, result.difference_mask, cv::MORPH_CLOSE,
                       close_kernel_);
    }
    result.obstacles = find_blobs(result.difference_mask, config_.min_area_px, config_.max_area_px);
  }
  previous_background_ = background;
  previous_valid_ = valid;
  return result;
}

}  // namespace relay::perception

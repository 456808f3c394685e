#include "relay/perception/attention_tracker.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace relay::perception {

AttentionTracker::AttentionTracker(const TargetRecognizer& recognizer, AttentionConfig config)
    : recognizer_(recognizer), config_(config) {}

cv::Rect AttentionTracker::search_window(const cv::Rect& window, cv::Size frame_size) const {
  const int gx =
      config_.margin_px + static_cast<int>(std::lround(config_.margin_fraction * window.width));
  const int gy =
      config_.margin_px + static_cast<int>(std::lround(config_.margin_fraction * window.height));
  const cv::Rect grown(window.x - gx, window.y - gy, window.width + 2 * gx, window.height + 2 * gy);
  return grown & cv::Rect(0, 0, frame_size.width, frame_size.height);
}

std::optional<cv::Rect> AttentionTracker::next_search_window(cv::Size frame_size) const {
  if (!window_) return std::nullopt;
  const cv::Rect moved = config_.predict_motion ? *window_ + motion_px_ : *window_;
  return search_window(moved, frame_size);
}

namespace {

cv::Point center_of(const cv::Rect& r) {
  return {r.x + r.width / 2, r.y + r.height / 2};
}

}  // namespace

TrackResult AttentionTracker::update(const cv::Mat& frame, const cv::Mat& region_mask) {
  TrackResult result;
  if (frame.empty()) {
    result.recognition.reject_reason = "empty frame";
    reset();
    return result;
  }
  const cv::Rect full(0, 0, frame.cols, frame.rows);
  // With the window search on, window_ is the last frame's: a window search that fails clears
  // it, so a motion is only ever measured between consecutive frames.
  const bool had_window = window_.has_value();
  const cv::Point last_center = had_window ? center_of(*window_) : cv::Point();
  const auto found = [&](const cv::Rect& window) {
    motion_px_ = had_window ? center_of(window) - last_center : cv::Point();
    window_ = window;
  };
  if (window_ && config_.enabled) {
    result.mode = SearchMode::kWindow;
    result.search_region = *next_search_window(frame.size());
    result.recognition =
        recognizer_.recognize(recognizer_.extract(frame, result.search_region), frame.size());
    if (result.recognition.recognized) {
      found(result.recognition.window);
      result.window = window_;
      return result;
    }
    reset();
    if (!config_.full_search_on_loss) return result;
    result.fell_back_to_full_frame = true;
  }
  if (!region_mask.empty() && cv::countNonZero(region_mask) > 0) {
    result.mode = SearchMode::kRegion;
    result.search_region = cv::boundingRect(region_mask);
    result.recognition = recognizer_.recognize(
        recognizer_.extract(frame, result.search_region, region_mask), frame.size());
  } else {
    result.mode = SearchMode::kFullFrame;
    result.search_region = full;
    result.recognition = recognizer_.recognize(recognizer_.extract(frame), frame.size());
  }
  if (result.recognition.recognized) {
    // Found again right after the window lost it: the displacement from the last frame is what
    // the window missed, and what the next window has to follow.
    found(result.recognition.window);
  }
  result.window = window_;
  return result;
}

cv::Mat background_image(const cv::Mat& frame, const std::optional<cv::Rect>& window,
                         cv::Mat* valid) {
  cv::Mat background = frame.clone();
  cv::Mat known(frame.size(), CV_8U, cv::Scalar(255));
  if (window) {
    const cv::Rect w = *window & cv::Rect(0, 0, frame.cols, frame.rows);
    if (!w.empty()) {
      background(w).setTo(cv::Scalar::all(0));
      known(w).setTo(0);
    }
  }
  if (valid != nullptr) *valid = known;
  return background;
}

}  // namespace relay::perception

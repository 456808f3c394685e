#include "relay/perception/motion_detector.hpp"

#include <opencv2/bgsegm.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace relay::perception {
namespace {

int ceil_div(int a, int b) {
  return (a + b - 1) / b;
}

cv::Mat ellipse_kernel(int size_px) {
  return size_px > 1 ? cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(size_px, size_px))
                     : cv::Mat();
}

}  // namespace

MotionDetector::MotionDetector(MotionDetectorConfig config) : config_(config) {
  if (config_.history < 1) throw std::invalid_argument("MotionDetector: history must be >= 1");
  if (config_.mixtures < 1 || config_.mixtures > 8) {
    throw std::invalid_argument("MotionDetector: mixtures must be in [1, 8]");
  }
  if (config_.background_ratio <= 0.0 || config_.background_ratio > 1.0) {
    throw std::invalid_argument("MotionDetector: background_ratio must be in (0, 1]");
  }
  if (config_.learning_rate > 1.0) {
    throw std::invalid_argument("MotionDetector: learning_rate must be <= 1 (negative = auto)");
  }
  if (config_.model_downscale < 1 || config_.model_downscale > 8) {
    throw std::invalid_argument("MotionDetector: model_downscale must be in [1, 8]");
  }
  if (config_.min_area_px < 0 || config_.max_area_px < config_.min_area_px) {
    throw std::invalid_argument("MotionDetector: need 0 <= min_area_px <= max_area_px");
  }
  open_kernel_ = ellipse_kernel(config_.open_kernel_px);
  close_kernel_ = ellipse_kernel(config_.close_kernel_px);
  reset();
}

void MotionDetector::reset() {
  if (config_.model == MotionDetectorConfig::Model::kMog) {
    model_ = cv::bgsegm::createBackgroundSubtractorMOG(
        config_.history, config_.mixtures, config_.background_ratio, config_.noise_sigma);
  } else {
    auto mog2 = cv::createBackgroundSubtractorMOG2(config_.history, config_.var_threshold, false);
    mog2->setNMixtures(config_.mixtures);
    mog2->setBackgroundRatio(config_.background_ratio);
    model_ = mog2;
  }
  frames_seen_ = 0;
  frame_size_ = cv::Size();
}

MotionResult MotionDetector::apply(const cv::Mat& frame) {
  if (frame.empty()) throw std::invalid_argument("MotionDetector: empty frame");
  if (frame.depth() != CV_8U) throw std::invalid_argument("MotionDetector: frame must be 8-bit");
  if (frame_size_.empty()) {
    frame_size_ = frame.size();
  } else if (frame.size() != frame_size_) {
    throw std::invalid_argument("MotionDetector: frame size changed from " +
                                std::to_string(frame_size_.width) + "x" +
                                std::to_string(frame_size_.height));
  }
  cv::Mat input;
  if (config_.grayscale && frame.channels() == 3) {
    cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
    input = gray_;
  } else if (config_.grayscale && frame.channels() == 4) {
    cv::cvtColor(frame, gray_, cv::COLOR_BGRA2GRAY);
    input = gray_;
  } else {
    input = frame;
  }
  const int scale = config_.model_downscale;
  if (scale > 1) {
    cv::resize(input, small_, cv::Size(ceil_div(input.cols, scale), ceil_div(input.rows, scale)), 0,
               0, cv::INTER_AREA);
    input = small_;
  }
  // The blur is in model pixels, so its reach in the frame stays the same at any scale.
  const double sigma = config_.blur_sigma / scale;
  if (sigma > 0.0) {
    // Into a buffer of our own: `input` may share the caller's frame, which must stay unblurred
    // for the feature extraction that follows in the pipeline.
    cv::GaussianBlur(input, blurred_, cv::Size(0, 0), sigma);
    input = blurred_;
  }

  MotionResult result;
  if (scale > 1) {
    model_->apply(input, model_mask_, config_.learning_rate);
    cv::resize(model_mask_, result.foreground_mask, frame.size(), 0, 0, cv::INTER_NEAREST);
  } else {
    model_->apply(input, result.foreground_mask, config_.learning_rate);
  }
  ++frames_seen_;
  // MOG2 marks shadows 127 when enabled; keep only certain foreground.
  cv::threshold(result.foreground_mask, result.foreground_mask, 200, 255, cv::THRESH_BINARY);
  if (!open_kernel_.empty()) {
    cv::morphologyEx(result.foreground_mask, result.foreground_mask, cv::MORPH_OPEN, open_kernel_);
  }
  if (!close_kernel_.empty()) {
    cv::morphologyEx(result.foreground_mask, result.foreground_mask, cv::MORPH_CLOSE,
                     close_kernel_);
  }
  result.blobs = find_blobs(result.foreground_mask, config_.min_area_px, config_.max_area_px);
  return result;
}

std::vector<MotionBlob> find_blobs(const cv::Mat& mask, int min_area_px, int max_area_px) {
  std::vector<MotionBlob> blobs;
  if (mask.empty()) return blobs;
  if (mask.type() != CV_8UC1) throw std::invalid_argument("find_blobs: mask must be CV_8UC1");
  // Labelling scans every pixel twice (2.5 ms at 640x480 even for a nearly empty mask); only the
  // box around the foreground can hold components, so only that is labelled.
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return blobs;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask(box), labels, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area_px || area > max_area_px) continue;
    MotionBlob blob;
    blob.box = cv::Rect(box.x + stats.at<int>(i, cv::CC_STAT_LEFT),
                        box.y + stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    blob.centroid =
        cv::Point2d(box.x + centroids.at<double>(i, 0), box.y + centroids.at<double>(i, 1));
    blob.area_px = area;
    blobs.push_back(blob);
  }
  return blobs;
}

MaskScore score_mask(const cv::Mat& predicted, const cv::Mat& truth) {
  if (predicted.size() != truth.size() || predicted.type() != CV_8UC1 || truth.type() != CV_8UC1) {
    throw std::invalid_argument("score_mask: masks must be CV_8UC1 of equal size");
  }
  cv::Mat p = predicted != 0;
  cv::Mat t = truth != 0;
  MaskScore s;
  s.true_positive = cv::countNonZero(p & t);
  s.false_positive = cv::countNonZero(p & ~t);
  s.false_negative = cv::countNonZero(~p & t);
  const double predicted_n = static_cast<double>(s.true_positive + s.false_positive);
  const double truth_n = static_cast<double>(s.true_positive + s.false_negative);
  s.precision = predicted_n > 0 ? s.true_positive / predicted_n : 1.0;
  s.recall = truth_n > 0 ? s.true_positive / truth_n : 1.0;
  s.f1 = (s.precision + s.recall) > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
  return s;
}

}  // namespace relay::perception

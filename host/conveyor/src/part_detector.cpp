#include "relay/conveyor/part_detector.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "relay/conveyor/region_properties.hpp"

namespace relay::conveyor {
namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// Kernels stay odd so that the morphology does not shift the blob (and its centroid) by half a
// pixel, and a kernel that was on stays at least 3 wide.
int scaled_kernel_px(int kernel_px, double scale) {
  if (kernel_px <= 1) return kernel_px;
  const int odd = 2 * static_cast<int>(std::floor(kernel_px * scale / 2.0)) + 1;
  return std::max(3, odd);
}

bool touches_border(const cv::Rect& box, cv::Size frame, int margin_px) {
  return box.x <= margin_px || box.y <= margin_px || box.x + box.width >= frame.width - margin_px ||
         box.y + box.height >= frame.height - margin_px;
}

}  // namespace

perception::MotionDetectorConfig default_belt_motion_config() {
  perception::MotionDetectorConfig c;
  c.model = perception::MotionDetectorConfig::Model::kMog;
  c.mixtures = 3;
  c.history = 200;
  c.background_ratio = 0.6;
  c.noise_sigma = 4.0;
  c.blur_sigma = 0.5;
  c.open_kernel_px = 3;
  c.close_kernel_px = 3;
  return c;
}

PartDetector::PartDetector(PartDetectorConfig config) : config_(std::move(config)) {
  if (!(config_.part_side_mm > 0.0) || !(config_.px_per_mm > 0.0)) {
    throw std::invalid_argument("PartDetector: part_side_mm and px_per_mm must be > 0");
  }
  if (config_.reference_width_px < 1) {
    throw std::invalid_argument("PartDetector: reference_width_px must be >= 1");
  }
  if (!(config_.min_partial_area_ratio > 0.0) || !(config_.min_area_ratio > 0.0) ||
      !(config_.max_area_ratio > config_.min_area_ratio)) {
    throw std::invalid_argument(
        "PartDetector: need 0 < min_partial_area_ratio, 0 < min_area_ratio < max_area_ratio");
  }
  if (!(config_.max_elongation >= 1.0)) {
    throw std::invalid_argument("PartDetector: max_elongation must be >= 1");
  }
  if (config_.border_margin_px < 0) {
    throw std::invalid_argument("PartDetector: border_margin_px must be >= 0");
  }
  // The background model's own checks, now rather than at the first frame.
  perception::MotionDetector check(config_.motion);
}

PartDetector::~PartDetector() = default;
PartDetector::PartDetector(PartDetector&&) noexcept = default;
PartDetector& PartDetector::operator=(PartDetector&&) noexcept = default;

double PartDetector::part_side_px_for_width(int width_px) const {
  return config_.part_side_mm * config_.px_per_mm * width_px / config_.reference_width_px;
}

std::uint64_t PartDetector::frames_seen() const {
  return motion_ ? motion_->frames_seen() : 0;
}

void PartDetector::reset() {
  motion_.reset();
  frame_size_ = cv::Size();
  frame_scale_ = 0.0;
  part_side_px_ = 0.0;
}

InputResult<bool> PartDetector::start_run(cv::Size size) {
  const double scale = static_cast<double>(size.width) / config_.reference_width_px;
  const double side_px = part_side_px_for_width(size.width);
  // Below a few pixels the centroid and the orientation are quantization, not measurement.
  constexpr double kMinSidePx = 4.0;
  if (side_px < kMinSidePx || size.height < 2 * kMinSidePx) {
    return Unexpected(InputError{InputErrorCode::kFrameTooSmall,
                                 "frame " + size_text(size) + " is too small: a part would be " +
                                     std::to_string(side_px) + " px across, need >= 4"});
  }
  perception::MotionDetectorConfig motion = config_.motion;
  if (config_.scale_motion_with_frame) {
    motion.blur_sigma *= scale;
    motion.open_kernel_px = scaled_kernel_px(motion.open_kernel_px, scale);
    motion.close_kernel_px = scaled_kernel_px(motion.close_kernel_px, scale);
  }
  // Blobs under 2 % of a part are specks of noise that survived the opening: neither measured
  // nor counted. Those up to the size limits are measured, and counted when rejected.
  constexpr double kSpeckAreaRatio = 0.02;
  motion.min_area_px =
      std::max(1, static_cast<int>(std::floor(kSpeckAreaRatio * side_px * side_px)));
  motion.max_area_px = size.area();
  motion_ = std::make_unique<perception::MotionDetector>(motion);
  frame_size_ = size;
  frame_scale_ = scale;
  part_side_px_ = side_px;
  spdlog::info(
      "conveyor detector: {} frames, part {:.1f} px across, blur sigma {:.2f}, open {} px, "
      "close {} px, blobs from {} px",
      size_text(size), side_px, motion.blur_sigma, motion.open_kernel_px, motion.close_kernel_px,
      motion.min_area_px);
  return true;
}

InputResult<PartDetection> PartDetector::detect(const cv::Mat& frame) {
  if (frame.empty()) return Unexpected(InputError{InputErrorCode::kEmptyFrame, "empty frame"});
  if (frame.type() != CV_8UC3) {
    return Unexpected(
        InputError{InputErrorCode::kWrongFrameType,
                   "frame type " + cv::typeToString(frame.type()) + ", need CV_8UC3 (BGR)"});
  }
  if (frame_size_.empty()) {
    InputResult<bool> started = start_run(frame.size());
    if (!started) return Unexpected(started.error());
  } else if (frame.size() != frame_size_) {
    return Unexpected(InputError{InputErrorCode::kFrameSizeChanged,
                                 "frame size changed from " + size_text(frame_size_) + " to " +
                                     size_text(frame.size()) + " (reset() starts a new run)"});
  }

  const Clock::time_point t0 = Clock::now();
  perception::MotionResult motion = motion_->apply(frame);
  const Clock::time_point t1 = Clock::now();

  PartDetection out;
  out.foreground_mask = std::move(motion.foreground_mask);
  for (const perception::MotionBlob& blob : motion.blobs) {
    Part part;
    if (measure(out.foreground_mask, blob, part)) {
      out.parts.push_back(part);
    } else {
      ++out.rejected_small;
    }
  }
  std::sort(out.parts.begin(), out.parts.end(),
            [](const Part& a, const Part& b) { return a.u_px < b.u_px; });
  const Clock::time_point t2 = Clock::now();
  out.gmm_ms = ms_between(t0, t1);
  out.regions_ms = ms_between(t1, t2);
  return out;
}

bool PartDetector::measure(const cv::Mat& foreground, const perception::MotionBlob& blob,
                           Part& part) const {
  // MotionBlob has no label image, and its box may hold pieces of a neighbour, so the blob's own
  // component is found again inside the box: the one that spans the whole box with its area.
  const cv::Mat roi = foreground(blob.box);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(roi, labels, stats, centroids, 8, CV_32S);
  int label = -1;
  for (int i = 1; i < n && label < 0; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) == blob.area_px &&
        stats.at<int>(i, cv::CC_STAT_WIDTH) == blob.box.width &&
        stats.at<int>(i, cv::CC_STAT_HEIGHT) == blob.box.height) {
      label = i;
    }
  }
  if (label < 0) return false;
  // A part whose colour is close to the belt's comes out with holes; the part is solid, so the
  // region inside its outline is what is measured.
  const cv::Mat component = labels == label;
  std::vector<std::vector<cv::Point>> outline;
  cv::findContours(component, outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled = cv::Mat::zeros(roi.size(), CV_8UC1);
  cv::drawContours(filled, outline, -1, cv::Scalar(255), cv::FILLED);

  const RegionProperties props = measure_region(filled, blob.box.tl());
  const double expected_area = part_side_px_ * part_side_px_;
  part.u_px = props.u_px;
  part.v_px = props.v_px;
  part.box = PixelBox{blob.box.x, blob.box.y, blob.box.width, blob.box.height};
  part.area_px = static_cast<int>(std::lround(props.area_px));
  part.orientation_deg = props.square_orientation_deg;
  part.squareness = props.squareness;
  part.elongation = props.elongation;
  part.partial = touches_border(blob.box, frame_size_, config_.border_margin_px);
  const double min_ratio = part.partial ? config_.min_partial_area_ratio : config_.min_area_ratio;
  if (props.area_px < min_ratio * expected_area) return false;
  if (props.area_px > config_.max_area_ratio * expected_area) {
    part.shape = PartShape::kMerged;
  } else if (!part.partial && props.elongation > config_.max_elongation) {
    part.shape = PartShape::kIrregular;
  } else {
    part.shape = PartShape::kPart;
  }
  return true;
}

}  // namespace relay::conveyor

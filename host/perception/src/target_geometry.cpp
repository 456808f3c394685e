#include "relay/perception/target_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace relay::perception {
namespace {

cv::Point2d project(const cv::Matx33d& H, double x, double y) {
  const cv::Vec3d p = H * cv::Vec3d(x, y, 1.0);
  return {p[0] / p[2], p[1] / p[2]};
}

}  // namespace

double CameraModel::focal_length_px() const {
  return (image_width_px / 2.0) / std::tan(horizontal_fov_deg * CV_PI / 360.0);
}

double CameraModel::principal_x() const {
  return principal_x_px < 0.0 ? image_width_px / 2.0 : principal_x_px;
}

TargetGeometry::TargetGeometry(cv::Size template_size, TargetGeometryConfig config)
    : template_size_(template_size), config_(config) {
  const CameraModel& cam = config_.camera;
  if (!(cam.horizontal_fov_deg > 0.0 && cam.horizontal_fov_deg < 180.0)) {
    throw std::invalid_argument("TargetGeometry: horizontal_fov_deg must be in (0, 180), got " +
                                std::to_string(cam.horizontal_fov_deg));
  }
  if (cam.image_width_px <= 0) {
    throw std::invalid_argument("TargetGeometry: image_width_px must be positive, got " +
                                std::to_string(cam.image_width_px));
  }
  if (!(config_.template_width_mm >= 0.0) || !std::isfinite(config_.template_width_mm)) {
    throw std::invalid_argument("TargetGeometry: template_width_mm must be >= 0, got " +
                                std::to_string(config_.template_width_mm));
  }
  if (!(config_.min_depth_mm >= 0.0 && config_.max_depth_mm > config_.min_depth_mm)) {
    throw std::invalid_argument("TargetGeometry: depth interval [" +
                                std::to_string(config_.min_depth_mm) + ", " +
                                std::to_string(config_.max_depth_mm) + "] is empty");
  }
  if (template_size_.width <= 0 || template_size_.height <= 0) {
    throw std::invalid_argument("TargetGeometry: empty template size");
  }
  focal_px_ = cam.focal_length_px();
}

double TargetGeometry::bearing_rad(double u_px) const {
  // Image columns grow to the right, REP-103 angles to the left.
  return std::atan2(config_.camera.principal_x() - u_px, focal_px_);
}

double TargetGeometry::apparent_width_px(const cv::Matx33d& H) const {
  const double w = template_size_.width;
  const double h = template_size_.height;
  const double along_x = cv::norm(project(H, w, h / 2) - project(H, 0, h / 2));
  const double along_y = cv::norm(project(H, w / 2, h) - project(H, w / 2, 0)) * (w / h);
  return std::max(along_x, along_y);
}

std::optional<double> TargetGeometry::median_depth_mm(const cv::Mat& depth_mm,
                                                      const std::array<cv::Point2f, 4>& corners,
                                                      int* valid_samples) const {
  if (valid_samples != nullptr) *valid_samples = 0;
  if (depth_mm.empty()) return std::nullopt;
  if (depth_mm.type() != CV_16UC1) {
    throw std::invalid_argument("TargetGeometry: depth image must be CV_16UC1 millimetres, got " +
                                cv::typeToString(depth_mm.type()));
  }
  const double s = static_cast<double>(depth_mm.cols) / config_.camera.image_width_px;
  std::vector<cv::Point> quad;
  for (const cv::Point2f& c : corners) quad.emplace_back(cvRound(c.x * s), cvRound(c.y * s));
  cv::Mat mask = cv::Mat::zeros(depth_mm.size(), CV_8U);
  cv::fillConvexPoly(mask, quad, cv::Scalar(255), cv::LINE_8);
  const int area = cv::countNonZero(mask);
  if (area == 0) return std::nullopt;

  std::vector<std::uint16_t> values;
  values.reserve(static_cast<std::size_t>(area));
  for (int y = 0; y < depth_mm.rows; ++y) {
    const auto* d = depth_mm.ptr<std::uint16_t>(y);
    const auto* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < depth_mm.cols; ++x) {
      if (m[x] != 0 && d[x] != 0 && d[x] >= config_.min_depth_mm && d[x] <= config_.max_depth_mm) {
        values.push_back(d[x]);
      }
    }
  }
  if (valid_samples != nullptr) *valid_samples = static_cast<int>(values.size());
  if (values.empty() || static_cast<double>(values.size()) < config_.min_valid_depth_share * area) {
    return std::nullopt;
  }
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return static_cast<double>(*mid);
  const auto lower = std::max_element(values.begin(), mid);
  return (static_cast<double>(*lower) + static_cast<double>(*mid)) / 2.0;
}

TargetObservation TargetGeometry::observe(const Recognition& recognition, std::uint64_t frame_seq,
                                          std::chrono::system_clock::time_point time,
                                          const cv::Mat& depth_mm) const {
  TargetObservation obs;
  obs.frame_seq = frame_seq;
  obs.time = time;
  if (!recognition.recognized) return obs;
  obs.recognized = true;
  obs.inliers = recognition.inliers;
  obs.confidence = recognition.inlier_share();

  const cv::Point2d c =
      project(recognition.homography, template_size_.width / 2.0, template_size_.height / 2.0);
  obs.center = PointPx{static_cast<float>(c.x), static_cast<float>(c.y)};
  obs.bearing_rad = bearing_rad(c.x);

  obs.apparent_width_px = apparent_width_px(recognition.homography);
  if (config_.template_width_mm > 0.0 && obs.apparent_width_px > 0.0) {
    obs.size_range_mm = focal_px_ * config_.template_width_mm / obs.apparent_width_px;
  }
  obs.depth_range_mm = median_depth_mm(depth_mm, recognition.corners, &obs.depth_samples);

  if (obs.depth_range_mm) {
    obs.range_mm = obs.depth_range_mm;
    obs.range_source = RangeSource::kDepth;
  } else if (obs.size_range_mm) {
    obs.range_mm = obs.size_range_mm;
    obs.range_source = RangeSource::kTemplateSize;
  }
  return obs;
}

}  // namespace relay::perception

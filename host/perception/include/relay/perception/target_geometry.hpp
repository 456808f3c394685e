#pragma once

// From a recognition (homography, corners) to a TargetObservation: bearing from a pinhole model of
// the Kinect v1 RGB camera (57 degrees horizontal field of view at 640 x 480, mobile-robot paper
// Table 2), range from the registered depth image when there is one, otherwise from the template's
// known physical width and its apparent width in the image.
#include <chrono>
#include <cstdint>
#include <opencv2/core.hpp>

#include "relay/perception/target_observation.hpp"
#include "relay/perception/target_recognizer.hpp"

namespace relay::perception {

struct CameraModel {
  double horizontal_fov_deg = 57.0;
  int image_width_px = 640;
  // Principal point column; negative means the image centre (width / 2).
  double principal_x_px = -1.0;

  // Pinhole: f = (width / 2) / tan(hfov / 2), about 589 px for the Kinect v1 RGB camera.
  double focal_length_px() const;
  double principal_x() const;
};

struct TargetGeometryConfig {
  CameraModel camera{};
  // Physical width of the printed template (the template image's full width). 0 = unknown: no
  // size-based range.
  double template_width_mm = 0.0;
  // Kinect v1 depth: millimetres, 0 = no reading; usable 0.8 m to 4.0 m (paper Table 2).
  double min_depth_mm = 800.0;
  double max_depth_mm = 4000.0;
  // A depth range needs at least this share of the quadrilateral's pixels valid; otherwise the
  // template size is used, because a few valid pixels are as likely to be the background.
  double min_valid_depth_share = 0.2;
};

class TargetGeometry {
 public:
  // Throws std::invalid_argument for a field of view outside (0, 180), a non-positive image width,
  // a negative template width, an empty depth interval or an empty template size.
  TargetGeometry(cv::Size template_size, TargetGeometryConfig config = {});

  // depth_mm: empty, or CV_16UC1 registered to the colour image (any size; the corners are scaled
  // by depth.cols / camera.image_width_px). Throws std::invalid_argument for another depth type.
  TargetObservation observe(const Recognition& recognition, std::uint64_t frame_seq,
                            std::chrono::system_clock::time_point time,
                            const cv::Mat& depth_mm = {}) const;

  // Horizontal bearing of image column u (REP-103, positive left of the optical axis).
  double bearing_rad(double u_px) const;
  // Template width in image pixels at the template's centre: the larger of the mid-line widths
  // measured along the template's x and (scaled by the aspect ratio) y axes, since foreshortening
  // only ever shortens one of them.
  double apparent_width_px(const cv::Matx33d& homography) const;
  // Median valid depth inside the quadrilateral; nothing when too few pixels are valid.
  std::optional<double> median_depth_mm(const cv::Mat& depth_mm,
                                        const std::array<cv::Point2f, 4>& corners,
                                        int* valid_samples = nullptr) const;

  const TargetGeometryConfig& config() const { return config_; }
  cv::Size template_size() const { return template_size_; }

 private:
  cv::Size template_size_;
  TargetGeometryConfig config_;
  double focal_px_;
};

}  // namespace relay::perception

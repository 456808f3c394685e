#pragma once

// Template recognition (mobile-robot paper section 4): features of the template computed once,
// ratio-test matching against the scene, RANSAC homography, and a plausibility check of the
// result before the target counts as recognized.
#include <array>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

#include "relay/perception/feature_matching.hpp"

namespace relay::perception {

struct RecognizerConfig {
  RatioMatchConfig matching{};
  // cv::RANSAC, cv::USAC_DEFAULT, cv::USAC_MAGSAC, cv::USAC_ACCURATE, ... (findHomography).
  // MAGSAC++ by default: in relay-host bench perception it kept the fewest wrong inliers on
  // graf1 -> graf3 (2.6 % against 5.1 % for RANSAC), the smallest corner errors on synthesized
  // scenes, and was the fastest of the four.
  int homography_method = cv::USAC_MAGSAC;
  double reprojection_threshold_px = 3.0;
  int max_iterations = 2000;
  double confidence = 0.995;
  int min_inliers = 10;
  // Inside a window of attention the target is already located: its strongest keypoints (by
  // det(H)) are enough to follow it, and orientation and descriptor cost the same for each, so
  // the window search keeps at most this many (0: all). A large target in a window otherwise
  // costs nearly what the full frame does. On the bench's synthesized scene 150 takes the window
  // search from about 9 ms to about 3.5 ms (2.3 ms with the AVX2 kernels in every octave and the
  // tracker's motion-predicted window) and the worst corner error from 4.6 to 5.9 px; 120 and
  // 100 save a tenth of a millisecond each and double the error (11.7 and 13.8 px). Full-frame
  // searches keep every keypoint.
  int window_max_keypoints = 150;
  // Bounds on the linear scale of the template in the scene (sqrt of the area ratio and of the
  // determinant of the affine part).
  double min_scale = 0.1;
  double max_scale = 8.0;
};

struct Recognition {
  bool recognized = false;
  std::string reject_reason;                    // empty when recognized
  cv::Matx33d homography = cv::Matx33d::eye();  // template px -> scene px
  std::array<cv::Point2f, 4> corners{};         // template tl, tr, br, bl in the scene
  cv::Rect window;                              // axis-aligned box of the corners, clipped
  int scene_keypoints = 0;
  int matches_before_ransac = 0;
  int inliers = 0;
  std::vector<cv::DMatch> matches;         // queryIdx: template keypoint, trainIdx: scene keypoint
  std::vector<uchar> inlier_mask;          // per entry of matches
  std::vector<cv::KeyPoint> scene_points;  // scene keypoints (full-frame coordinates)

  double inlier_share() const {
    return matches_before_ransac > 0 ? static_cast<double>(inliers) / matches_before_ransac : 0.0;
  }
};

class TargetRecognizer {
 public:
  // features defaults to relay::perception::Surf. Throws std::invalid_argument for an empty
  // template or one without enough features to ever reach min_inliers.
  TargetRecognizer(const cv::Mat& template_image, RecognizerConfig config = {},
                   cv::Ptr<cv::Feature2D> features = nullptr);

  // Features of `image` restricted to `roi` and to the nonzero pixels of `mask` (full-image size)
  // if given; keypoints in full-image coordinates. Only the ROI is processed: our Surf searches it
  // in place (Surf::detect_and_compute_in), any other Feature2D gets the cropped ROI.
  FeatureSet extract(const cv::Mat& image, const cv::Rect& roi = {},
                     const cv::Mat& mask = {}) const;

  Recognition recognize(const cv::Mat& scene) const;
  Recognition recognize(const FeatureSet& scene, cv::Size scene_size) const;

  const FeatureSet& template_features() const { return template_features_; }
  cv::Size template_size() const { return template_size_; }
  const RecognizerConfig& config() const { return config_; }
  cv::Ptr<cv::Feature2D> features() const { return features_; }

 private:
  RecognizerConfig config_;
  cv::Ptr<cv::Feature2D> features_;
  cv::Size template_size_;
  FeatureSet template_features_;
};

// Checks a template->scene homography: finite, corners in front of the camera, non-degenerate
// affine part, convex projected quadrilateral, scale within bounds. Returns an empty string when
// plausible, otherwise why not.
std::string check_homography(const cv::Matx33d& H, cv::Size template_size, double min_scale,
                             double max_scale, std::array<cv::Point2f, 4>* corners = nullptr);

}  // namespace relay::perception

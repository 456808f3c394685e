#pragma once

// Grasp point under occlusion (grasping paper, Fig. 4): the template is split into equal bins
// along its longer axis; per bin the RANSAC inliers of the current frame are compared with the
// template keypoints in that bin, and the bin keeping the highest share is the least occluded,
// so the gripper goes to its center.
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "relay/perception/target_recognizer.hpp"

namespace relay::perception {

struct GraspBin {
  int index = 0;
  cv::Rect2f template_rect;  // in template pixels
  int template_keypoints = 0;
  int inliers = 0;
  double ratio = 0.0;                    // inliers / template_keypoints
  std::array<cv::Point2f, 4> corners{};  // projected into the frame
  cv::Point2f center;                    // projected bin center
};

struct GraspChoice {
  std::vector<GraspBin> bins;
  int best = -1;
  cv::Point2f grasp_point;  // frame px
};

class GraspBinSelector {
 public:
  // Throws std::invalid_argument for bin_count < 1 or an empty template size.
  GraspBinSelector(cv::Size template_size, const std::vector<cv::KeyPoint>& template_keypoints,
                   int bin_count = 3);

  // Nothing when the target was not recognized.
  std::optional<GraspChoice> select(const Recognition& recognition) const;

  int bin_of(const cv::Point2f& template_point) const;
  const std::vector<cv::Rect2f>& bin_rects() const { return rects_; }
  const std::vector<int>& template_counts() const { return counts_; }

 private:
  cv::Size template_size_;
  bool along_x_;
  std::vector<cv::Rect2f> rects_;
  std::vector<int> counts_;
  std::vector<int> keypoint_bin_;  // bin of each template keypoint
};

}  // namespace relay::perception

#pragma once

// Nearest / second-nearest neighbour matching with Lowe's ratio test (0.65 in the mobile-robot
// paper), optionally only between features of equal Laplacian sign (KeyPoint::class_id), which
// both halves the search and removes a class of false matches (Bay et al. 2008, section 4.3).
#include <opencv2/core.hpp>
#include <vector>

namespace relay::perception {

struct FeatureSet {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // one row per keypoint

  bool empty() const { return keypoints.empty(); }
  std::size_t size() const { return keypoints.size(); }
};

struct RatioMatchConfig {
  double ratio = 0.65;
  bool same_laplacian_sign = true;
};

// DMatch::queryIdx indexes `query`, trainIdx `train`, distance is the nearest distance.
// CV_32F descriptors use L2, CV_8U descriptors Hamming. Throws std::invalid_argument when the
// descriptor types or widths differ.
std::vector<cv::DMatch> ratio_match(const FeatureSet& query, const FeatureSet& train,
                                    const RatioMatchConfig& config = {});

}  // namespace relay::perception

#pragma once

// Matching quality against ground truth: graf1 -> graf3 (the mobile-robot paper's Table 4) and
// box -> box_in_scene recognition.
#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

#include "bench_scenes.hpp"

namespace relay::bench::perception_bench {

constexpr double kWrongReprojectionPx = 3.0;
constexpr double kGrossReprojectionPx = 10.0;

struct GrafRow {
  std::string detector;
  std::string method;
  int template_keypoints = 0;
  int scene_keypoints = 0;
  int matches = 0;
  double wrong_before = 0.0;
  int inliers = 0;
  int correct_inliers = 0;
  double wrong_after = 0.0;
  // Inliers more than kGrossReprojectionPx off the ground truth: outright mismatches, as opposed to
  // the 3 to 10 px near misses of correct matches that H1to3p does not model exactly.
  double gross_after = 0.0;
  double ransac_ms = 0.0;
};

// One row per homography method.
std::vector<GrafRow> bench_graf(const GrafPair& graf, cv::Ptr<cv::Feature2D> features,
                                const std::string& name, bool same_sign);

struct BoxRow {
  std::string method;
  bool recognized = false;
  int matches = 0;
  int inliers = 0;
  double corner_error_px = 0.0;
  std::string reject_reason;
};

// TargetRecognizer with each homography method; corner error against an independent SIFT estimate.
std::vector<BoxRow> bench_box(const std::string& data_dir);

}  // namespace relay::bench::perception_bench

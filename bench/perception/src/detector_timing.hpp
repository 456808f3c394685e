#pragma once

// Detect + describe, the grasping paper's Table 1 cases plus graf1.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bench_scenes.hpp"

namespace relay::bench::perception_bench {

// The window case's keypoint budget, the tracker's (RecognizerConfig::window_max_keypoints),
// given to every detector so that each describes as many keypoints there.
int window_keypoint_budget();
// The case names as every output shows them; the window's says that the budget applies to all.
std::string window_case_name();
const std::vector<std::string>& detector_cases();  // full frame, GMM region, window, graf1

struct DetectorTiming {
  std::string detector;
  int threads = 1;
  std::string case_name;
  double median_ms = 0.0;
  double p90_ms = 0.0;
  double median_keypoints = 0.0;
  double median_cpu_ms = 0.0;
};

// Every detector and case with 1 thread, then with `all_threads`; graf1 at most 20 runs.
std::vector<DetectorTiming> bench_detectors(const BenchFrames& b, const cv::Mat& graf1,
                                            int all_threads);
constexpr int kGrafTimingRuns = 20;

}  // namespace relay::bench::perception_bench

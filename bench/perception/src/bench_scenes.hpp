#pragma once

// The images the benchmark runs on: synthesized frames with what Table 1's three cases need, and
// the graf pair at 640x480 with its ground truth.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "relay/perception/scene_synthesizer.hpp"

namespace relay::bench::perception_bench {

constexpr int kWarmupFrames = 30;

struct BenchFrames {
  std::vector<perception::SyntheticFrame> frames;  // the timed frames, after GMM warm-up
  std::vector<cv::Mat> gray;
  std::vector<cv::Mat> foreground;  // GMM mask per timed frame
  // Window of attention: where the tracker searches a frame after finding the target at its
  // true corners in the two frames before (moved by their displacement, grown by the margin).
  std::vector<cv::Rect> windows;
  std::vector<perception::SyntheticFrame> all;  // warm-up + timed, for the pipeline
};

BenchFrames make_frames(const cv::Mat& tmpl, int count);

// The graf pair at the 640x480 (both images are 800x640), with the ground-truth homography
// carried over: H' = S H S^-1, S = diag(sx, sy, 1).
struct GrafPair {
  cv::Mat g1, g3;
  cv::Mat H;  // CV_64F, g1 -> g3 at the resized scale
};

GrafPair load_graf(const std::string& data_dir);

}  // namespace relay::bench::perception_bench

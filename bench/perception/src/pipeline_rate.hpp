#pragma once

// The whole per-frame pipeline on one core, in frames per second, in several variants.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bench_scenes.hpp"

namespace relay::bench::perception_bench {

inline const std::string kDefaultVariant = "MOG color (default)";
// The definition of the per-frame pipeline: GMM + windowed SURF + match + RANSAC.
inline const std::string kCoreVariant = "GMM+SURF+match+RANSAC";

struct PipelineRow {
  std::string variant;
  int frames = 0;
  double median_ms = 0.0;
  double mean_ms = 0.0;
  double fps = 0.0;
  double cpu_fps = 0.0;  // from process CPU time: what the chain costs without preemption
  int recognized = 0;
  int window_frames = 0;
  double max_corner_error_px = 0.0;
};

// Also writes the overlay of the default variant's last frame to overlay_path.
std::vector<PipelineRow> bench_pipeline(const cv::Mat& tmpl, const BenchFrames& b,
                                        const std::filesystem::path& overlay_path);

}  // namespace relay::bench::perception_bench

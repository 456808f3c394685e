#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace relay::report {

struct HistogramOptions {
  std::string title;
  std::string value_label;  // e.g. "commit-to-CAN latency, ms"
  int bins = 40;
  int width_px = 1000;
  int height_px = 500;
};

// Histogram of `values` with the p50 and p99 marked.
void write_histogram(const std::filesystem::path& png, const std::vector<double>& values,
                     const HistogramOptions& options);

}  // namespace relay::report

#pragma once

// Grouped bar charts drawn with OpenCV primitives, for benchmark output.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace relay::perception {

struct BarChart {
  std::string title;
  std::string unit;
  std::vector<std::string> groups;          // x axis categories
  std::vector<std::string> series;          // one color per series, shown in the legend
  std::vector<std::vector<double>> values;  // values[series][group]; NaN = no bar
};

cv::Mat draw_bar_chart(const BarChart& chart, cv::Size size = {960, 540});

}  // namespace relay::perception

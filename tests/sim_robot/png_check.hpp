#pragma once

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

namespace relay::sim_robot::testing {

struct PngFacts {
  int width = 0;
  int height = 0;
  double drawn_fraction = 0.0;  // pixels that are not the white background
  std::size_t colours = 0;      // distinct colours (quantised to 32 levels per channel)
};

// What a plot must have to be more than an empty canvas.
inline PngFacts inspect_png(const std::filesystem::path& file) {
  PngFacts facts;
  const cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (image.empty()) return facts;
  facts.width = image.cols;
  facts.height = image.rows;
  std::size_t drawn = 0;
  std::set<int> colours;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const cv::Vec3b p = image.at<cv::Vec3b>(r, c);
      if (p[0] != 255 || p[1] != 255 || p[2] != 255) ++drawn;
      colours.insert((p[0] / 32) * 64 + (p[1] / 32) * 8 + p[2] / 32);
    }
  }
  facts.drawn_fraction = static_cast<double>(drawn) / (static_cast<double>(image.total()));
  facts.colours = colours.size();
  return facts;
}

}  // namespace relay::sim_robot::testing

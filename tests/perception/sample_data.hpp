#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

namespace relay::perception::test {

inline std::string sample_path(const std::string& name) {
  return (std::filesystem::path(RELAY_OPENCV_SAMPLES_DIR) / name).string();
}

inline bool have_sample(const std::string& name) {
  return std::filesystem::exists(sample_path(name));
}

inline cv::Mat load_gray(const std::string& name) {
  return cv::imread(sample_path(name), cv::IMREAD_GRAYSCALE);
}

// Ground-truth homography shipped with the graf pair.
inline cv::Matx33d load_graf_homography() {
  cv::FileStorage fs(sample_path("H1to3p.xml"), cv::FileStorage::READ);
  cv::Mat H;
  fs.getFirstTopLevelNode() >> H;
  H.convertTo(H, CV_64F);
  return cv::Matx33d(H);
}

}  // namespace relay::perception::test

#define RELAY_REQUIRE_SAMPLE(name)                                                       \
  do {                                                                                   \
    if (!::relay::perception::test::have_sample(name)) {                                 \
      GTEST_SKIP() << "OpenCV sample " << name << " not installed (package opencv-doc)"; \
    }                                                                                    \
  } while (0)

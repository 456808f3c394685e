#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace relay::report::detail {

// Shared drawing conventions so every chart the product writes looks alike.
inline const cv::Scalar kBackground(255, 255, 255);
inline const cv::Scalar kInk(40, 40, 40);
inline const cv::Scalar kGrid(225, 225, 225);
inline const cv::Scalar kAccent(180, 110, 30);
inline const cv::Scalar kMark(40, 40, 200);

void put_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale = 0.5,
              const cv::Scalar& color = kInk, int thickness = 1);
int text_width(const std::string& text, double scale = 0.5, int thickness = 1);
std::string format_value(double value);
void save_png(const cv::Mat& image, const std::string& path);

}  // namespace relay::report::detail

#include "bar_chart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace relay::perception {
namespace {

const std::vector<cv::Scalar>& palette() {
  static const std::vector<cv::Scalar> colors{{180, 119, 31},  {14, 127, 255},  {44, 160, 44},
                                              {40, 39, 214},   {189, 103, 148}, {75, 86, 140},
                                              {194, 119, 227}, {127, 127, 127}};
  return colors;
}

std::string format_value(double v) {
  char buf[32];
  if (std::abs(v) >= 100.0) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else if (std::abs(v) >= 10.0) {
    std::snprintf(buf, sizeof(buf), "%.1f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.2f", v);
  }
  return buf;
}

}  // namespace

cv::Mat draw_bar_chart(const BarChart& chart, cv::Size size) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), grid(220, 220, 220);
  const int left = 70, right = 20, top = 60, bottom = 90;
  const cv::Rect plot(left, top, size.width - left - right, size.height - top - bottom);
  cv::putText(img, chart.title, {left, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.7, black, 2, cv::LINE_AA);

  double max_v = 0.0;
  for (const auto& s : chart.values) {
    for (double v : s) {
      if (std::isfinite(v)) max_v = std::max(max_v, v);
    }
  }
  if (max_v <= 0.0) max_v = 1.0;
  max_v *= 1.1;
  for (int t = 0; t <= 5; ++t) {
    const double v = max_v * t / 5.0;
    const int y = plot.y + plot.height - static_cast<int>(plot.height * t / 5.0);
    cv::line(img, {plot.x, y}, {plot.x + plot.width, y}, grid, 1);
    cv::putText(img, format_value(v), {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1,
                cv::LINE_AA);
  }
  cv::putText(img, chart.unit, {5, top - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
              cv::LINE_AA);

  const int n_groups = std::max<int>(1, static_cast<int>(chart.groups.size()));
  const int n_series = std::max<int>(1, static_cast<int>(chart.series.size()));
  const double group_w = static_cast<double>(plot.width) / n_groups;
  const double bar_w = group_w * 0.8 / n_series;
  for (int g = 0; g < static_cast<int>(chart.groups.size()); ++g) {
    const int gx = plot.x + static_cast<int>(g * group_w);
    for (int s = 0; s < static_cast<int>(chart.values.size()); ++s) {
      if (g >= static_cast<int>(chart.values[s].size())) continue;
      const double v = chart.values[s][g];
      if (!std::isfinite(v)) continue;
      const int x0 = gx + static_cast<int>(group_w * 0.1 + s * bar_w);
      const int h = static_cast<int>(plot.height * v / max_v);
      const cv::Rect bar(x0, plot.y + plot.height - h, std::max(1, static_cast<int>(bar_w) - 2), h);
      cv::rectangle(img, bar, palette()[s % palette().size()], cv::FILLED);
      cv::putText(img, format_value(v), {x0, bar.y - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, black, 1,
                  cv::LINE_AA);
    }
    cv::putText(img, chart.groups[g], {gx + 4, plot.y + plot.height + 20}, cv::FONT_HERSHEY_SIMPLEX,
                0.42, black, 1, cv::LINE_AA);
  }
  cv::line(img, {plot.x, plot.y + plot.height}, {plot.x + plot.width, plot.y + plot.height}, black,
           1);
  int lx = left;
  for (int s = 0; s < static_cast<int>(chart.series.size()); ++s) {
    cv::rectangle(img, cv::Rect(lx, size.height - 35, 14, 14), palette()[s % palette().size()],
                  cv::FILLED);
    cv::putText(img, chart.series[s], {lx + 20, size.height - 23}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                black, 1, cv::LINE_AA);
    lx += 30 + 9 * static_cast<int>(chart.series[s].size());
  }
  return img;
}

}  // namespace relay::perception

#include "relay/report/grouped_bar_chart.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "relay/report/plot_canvas.hpp"

namespace relay::report {

using namespace palette;

void write_grouped_bar_chart(const std::filesystem::path& png, const GroupedBarChart& chart) {
  const cv::Size size(chart.width_px, chart.height_px);
  const int left = 70, right = 20, top = 60, bottom = 90;
  cv::Mat image = titled_chart(size.width, size.height, chart.title, {left, 30});
  const cv::Rect plot(left, top, size.width - left - right, size.height - top - bottom);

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
    cv::line(image, {plot.x, y}, {plot.x + plot.width, y}, kGrid, 1);
    put_text(image, format_value(v), {5, y + 4}, 0.4);
  }
  put_text(image, chart.value_label, {5, top - 10}, 0.45);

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
      cv::rectangle(image, bar, series(s), cv::FILLED);
      put_text(image, format_value(v), {x0, bar.y - 4}, 0.35);
    }
    put_text(image, chart.groups[g], {gx + 4, plot.y + plot.height + 20}, 0.42);
  }
  cv::line(image, {plot.x, plot.y + plot.height}, {plot.x + plot.width, plot.y + plot.height}, kInk,
           1);
  int lx = left;
  for (int s = 0; s < static_cast<int>(chart.series.size()); ++s) {
    cv::rectangle(image, cv::Rect(lx, size.height - 35, 14, 14), series(s), cv::FILLED);
    put_text(image, chart.series[s], {lx + 20, size.height - 23}, 0.45);
    lx += 30 + text_width(chart.series[s], 0.45);
  }
  save_png(image, png, "");
}

}  // namespace relay::report

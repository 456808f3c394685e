#include "relay/report/bar_chart.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "relay/report/plot_canvas.hpp"

namespace relay::report {

using namespace palette;

void write_bar_chart(const std::filesystem::path& png, const std::vector<Bar>& bars,
                     const BarChartOptions& options) {
  cv::Mat image = titled_chart(options.width_px, options.height_px, options.title);
  int label_w = 0;
  for (const Bar& b : bars) label_w = std::max(label_w, text_width(b.label));
  const int left = 30 + label_w;
  const int right = options.width_px - 110;
  const int top = 60;
  const int bottom = options.height_px - 50;
  double max_v = 0.0;
  double min_v = 1e300;
  for (const Bar& b : bars) {
    max_v = std::max(max_v, b.value + b.spread);
    if (b.value > 0) min_v = std::min(min_v, b.value);
  }
  if (max_v <= 0) max_v = 1;
  const bool log = options.log_scale && min_v < 1e300 && min_v > 0;
  const double lo = log ? std::pow(10.0, std::floor(std::log10(min_v))) : 0.0;
  const double hi = log ? std::pow(10.0, std::ceil(std::log10(max_v))) : max_v * 1.05;
  auto x_of = [&](double v) {
    double t =
        log ? (std::log10(std::max(v, lo)) - std::log10(lo)) / (std::log10(hi) - std::log10(lo))
            : v / hi;
    return left + static_cast<int>(std::clamp(t, 0.0, 1.0) * (right - left));
  };
  // Grid: decades on a log axis, fifths on a linear one.
  std::vector<double> ticks;
  if (log) {
    for (double t = lo; t <= hi * 1.0001; t *= 10) ticks.push_back(t);
  } else {
    for (int i = 0; i <= 5; ++i) ticks.push_back(hi * i / 5.0);
  }
  for (double t : ticks) {
    const int x = x_of(t);
    cv::line(image, {x, top}, {x, bottom}, kGrid, 1);
    put_text(image, format_value(t), {x - 10, bottom + 18}, 0.4);
  }
  put_text(image, options.value_label + (log ? " (log scale)" : ""), {left, bottom + 40}, 0.5);
  const int n = std::max<int>(1, static_cast<int>(bars.size()));
  const int slot = (bottom - top) / n;
  const int thick = std::max(6, slot * 6 / 10);
  for (int i = 0; i < static_cast<int>(bars.size()); ++i) {
    const Bar& b = bars[i];
    const int y = top + i * slot + (slot - thick) / 2;
    put_text(image, b.label, {15, y + thick / 2 + 5});
    const int x1 = x_of(b.value);
    cv::rectangle(image, {left, y}, {std::max(left + 1, x1), y + thick}, kAccent, cv::FILLED);
    int label_x = x1 + 6;
    if (b.spread > 0) {
      const int xa = x_of(std::max(b.value - b.spread, log ? lo : 0.0));
      const int xb = x_of(b.value + b.spread);
      cv::line(image, {xa, y + thick / 2}, {xb, y + thick / 2}, kInk, 1);
      cv::line(image, {xb, y + 2}, {xb, y + thick - 2}, kInk, 1);
      label_x = std::max(label_x, xb + 6);  // the value must not sit on its own whisker
    }
    put_text(image, format_value(b.value), {label_x, y + thick / 2 + 5}, 0.45);
  }
  save_png(image, png, "");
}

}  // namespace relay::report

#include "relay/report/histogram.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "relay/report/plot_canvas.hpp"
#include "relay/summary_stats.hpp"

namespace relay::report {

using namespace palette;

void write_histogram(const std::filesystem::path& png, const std::vector<double>& values,
                     const HistogramOptions& options) {
  cv::Mat image = titled_chart(options.width_px, options.height_px, options.title);
  const int left = 60, right = options.width_px - 30, top = 60, bottom = options.height_px - 60;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted.empty() ? 0.0 : std::min(0.0, sorted.front());
  const double hi = sorted.empty() ? 1.0 : std::max(sorted.back(), lo + 1e-9) * 1.02;
  const int bins = std::max(1, options.bins);
  std::vector<int> counts(bins, 0);
  for (double v : sorted) {
    const int b = std::clamp(static_cast<int>((v - lo) / (hi - lo) * bins), 0, bins - 1);
    ++counts[b];
  }
  const int max_count = std::max(1, *std::max_element(counts.begin(), counts.end()));
  auto x_of = [&](double v) {
    return left + static_cast<int>((v - lo) / (hi - lo) * (right - left));
  };
  for (int b = 0; b < bins; ++b) {
    const int x0 = left + b * (right - left) / bins;
    const int x1 = left + (b + 1) * (right - left) / bins - 1;
    const int h = counts[b] * (bottom - top) / max_count;
    if (h > 0) cv::rectangle(image, {x0, bottom - h}, {x1, bottom}, kAccent, cv::FILLED);
  }
  cv::line(image, {left, bottom}, {right, bottom}, kInk, 1);
  for (int i = 0; i <= 5; ++i) {
    const double v = lo + (hi - lo) * i / 5.0;
    put_text(image, format_value(v), {x_of(v) - 10, bottom + 18}, 0.4);
  }
  put_text(image, std::to_string(max_count), {10, top + 10}, 0.4);
  const double p50 = percentile_of_sorted(sorted, 0.50);
  const double p99 = percentile_of_sorted(sorted, 0.99);
  for (auto [p, name] : {std::pair{p50, "p50"}, std::pair{p99, "p99"}}) {
    const int x = x_of(p);
    cv::line(image, {x, top}, {x, bottom}, kMark, 1);
    put_text(image, std::string(name) + " " + format_value(p), {x + 4, top + 14}, 0.45, kMark);
  }
  put_text(image, options.value_label + "   n=" + std::to_string(values.size()),
           {left, bottom + 42}, 0.5);
  save_png(image, png, "");
}

}  // namespace relay::report

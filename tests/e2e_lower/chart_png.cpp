#include "chart_png.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "relay/report/palette.hpp"
#include "relay/summary_stats.hpp"

namespace relay::e2e {

namespace {

bool is(const cv::Mat& image, int row, int column, const cv::Scalar& colour) {
  const cv::Vec3b p = image.at<cv::Vec3b>(row, column);
  return p[0] == colour[0] && p[1] == colour[1] && p[2] == colour[2];
}

// Pixels x with x = axis_left + floor(v * scale), for every scale the lines allow.
struct Span {
  int first = 0;
  int last = 0;
};

}  // namespace

HistogramPicture read_histogram_png(const std::filesystem::path& png) {
  using namespace report::palette;
  HistogramPicture h;
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  if (image.empty()) return h;
  // The axis: the longest run of ink in a row (text is anti-aliased, the axis is not), crossed
  // by the percentile lines.
  auto on_axis = [&](int r, int c) { return is(image, r, c, kInk) || is(image, r, c, kMark); };
  int longest = 0;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols;) {
      int end = c;
      while (end < image.cols && on_axis(r, end)) ++end;
      if (end - c > longest) {
        longest = end - c;
        h.axis_row = r;
        h.axis_left = c;
        h.axis_right = end - 1;
      }
      c = std::max(end, c + 1);
    }
  }
  if (longest < image.cols / 2 || h.axis_row < 1) return h;
  const int above = h.axis_row - 1;
  h.plot_top = h.axis_row;
  for (int c = h.axis_left; c <= h.axis_right; ++c) {
    if (!is(image, above, c, kMark)) continue;
    int r = above;
    while (r > 0 && is(image, r - 1, c, kMark)) --r;
    h.percentile_columns.push_back(c);
    h.plot_top = std::min(h.plot_top, r);
  }
  auto bar_at = [&](int c) {
    if (is(image, above, c, kAccent)) return true;
    // A percentile line drawn over a bar.
    return is(image, above, c, kMark) && ((c > 0 && is(image, above, c - 1, kAccent)) ||
                                          (c + 1 < image.cols && is(image, above, c + 1, kAccent)));
  };
  for (int c = h.axis_left; c <= h.axis_right;) {
    if (!bar_at(c)) {
      ++c;
      continue;
    }
    HistogramPicture::Bar bar{c, c, above};
    for (; c <= h.axis_right && bar_at(c); ++c) {
      bar.last_column = c;
      // Up to the background above the bar: a percentile's label may be written over its top.
      for (int r = above; r >= 0 && !is(image, r, c, kBackground); --r) {
        if (is(image, r, c, kAccent)) bar.top_row = std::min(bar.top_row, r);
      }
    }
    h.bars.push_back(bar);
  }
  h.read = true;
  return h;
}

std::string histogram_mismatch(const HistogramPicture& h, const std::vector<double>& values_ms) {
  std::ostringstream why;
  if (!h.read) return "no axis found (not a histogram, or not readable)";
  if (values_ms.empty()) return "no values to compare with";
  if (h.percentile_columns.empty() || h.percentile_columns.size() > 2) {
    why << h.percentile_columns.size() << " percentile lines, not one or two";
    return why.str();
  }
  // The axis starts at 0, or at the smallest value when one is below 0 (two processes stamp a
  // latency's two ends).
  const double origin = std::min(0.0, *std::min_element(values_ms.begin(), values_ms.end()));
  const double p50 = percentile(values_ms, 0.50) - origin;
  const double p99 = percentile(values_ms, 0.99) - origin;
  const int x50 = h.percentile_columns.front() - h.axis_left;
  const int x99 = h.percentile_columns.back() - h.axis_left;
  // A value v is drawn at floor((v - origin) * scale) from the axis' left end. Each line bounds
  // the scale; a tenth of a pixel of slack for the values read back from CSV with 3 decimals.
  const double scale_lo = std::max((x50 - 0.1) / p50, (x99 - 0.1) / p99);
  const double scale_hi = std::min((x50 + 1.1) / p50, (x99 + 1.1) / p99);
  if (scale_lo > scale_hi) {
    why << "the lines at +" << x50 << " and +" << x99 << " px are not p50 " << p50 + origin
        << " and p99 " << p99 + origin << " of one axis from " << origin;
    return why.str();
  }
  // Where each sample must be: one more pixel each side for where its bin's bar begins/ends.
  std::vector<Span> at;
  for (double v : values_ms) {
    at.push_back({h.axis_left + static_cast<int>(std::floor((v - origin) * scale_lo)) - 1,
                  h.axis_left + static_cast<int>(std::floor((v - origin) * scale_hi)) + 1});
    if (at.back().first > h.axis_right) {
      why << "sample " << v << " ms lies right of the axis";
      return why.str();
    }
  }
  for (std::size_t i = 0; i < values_ms.size(); ++i) {
    const bool covered = std::any_of(h.bars.begin(), h.bars.end(), [&](const auto& bar) {
      return bar.first_column <= at[i].last && at[i].first <= bar.last_column;
    });
    if (!covered) {
      why << "no bar over sample " << values_ms[i] << " ms (columns " << at[i].first << ".."
          << at[i].last << ")";
      return why.str();
    }
  }
  int highest = h.axis_row;
  for (const auto& bar : h.bars) {
    const bool has_sample = std::any_of(at.begin(), at.end(), [&](const Span& s) {
      return bar.first_column <= s.last && s.first <= bar.last_column;
    });
    if (!has_sample) {
      why << "a bar at columns " << bar.first_column << ".." << bar.last_column
          << " where there is no sample";
      return why.str();
    }
    highest = std::min(highest, bar.top_row);
  }
  if (std::abs(highest - h.plot_top) > 1) {
    why << "the fullest bar reaches row " << highest << ", the lines row " << h.plot_top;
    return why.str();
  }
  return "";
}

BarChartPicture read_bar_chart_png(const std::filesystem::path& png) {
  using namespace report::palette;
  BarChartPicture b;
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  if (image.empty()) return b;
  // Grid lines run the plot's height; bars cover parts of them, so half of it is enough.
  for (int c = 0; c < image.cols; ++c) {
    int grid = 0;
    for (int r = 0; r < image.rows; ++r) grid += is(image, r, c, kGrid);
    if (grid > image.rows / 4) b.grid_columns.push_back(c);
  }
  b.bars_left = image.cols;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < b.bars_left; ++c) {
      if (is(image, r, c, kAccent)) b.bars_left = c;
    }
  }
  if (b.bars_left == image.cols) return b;
  for (int r = 0; r < image.rows;) {
    if (!is(image, r, b.bars_left, kAccent)) {
      ++r;
      continue;
    }
    BarChartPicture::Bar bar{r, r, b.bars_left};
    for (; r < image.rows && is(image, r, b.bars_left, kAccent); ++r) bar.last_row = r;
    const int middle = (bar.first_row + bar.last_row) / 2;
    while (bar.last_column + 1 < image.cols && is(image, middle, bar.last_column + 1, kAccent)) {
      ++bar.last_column;
    }
    b.bars.push_back(bar);
  }
  b.read = true;
  return b;
}

std::string log_bar_chart_mismatch(const BarChartPicture& b, const std::vector<double>& values) {
  std::ostringstream why;
  if (!b.read) return "no bars found";
  if (b.bars.size() != values.size()) {
    why << b.bars.size() << " bars for " << values.size() << " values";
    return why.str();
  }
  // The axis spans the positive values; a value at or below 0 is drawn as the shortest bar.
  double smallest = 0.0;
  for (double v : values) {
    if (v > 0 && (smallest == 0.0 || v < smallest)) smallest = v;
  }
  if (smallest == 0.0) return "no positive value for a log axis";
  const double decade_lo = std::floor(std::log10(smallest));
  const double decade_hi = std::ceil(std::log10(*std::max_element(values.begin(), values.end())));
  const auto decades = static_cast<std::size_t>(decade_hi - decade_lo);
  if (b.grid_columns.size() != decades + 1) {
    why << b.grid_columns.size() << " grid lines for the decades 1e" << decade_lo << " .. 1e"
        << decade_hi;
    return why.str();
  }
  const int left = b.grid_columns.front();
  const int right = b.grid_columns.back();
  if (left != b.bars_left) {
    why << "the bars start at column " << b.bars_left << ", the first decade at " << left;
    return why.str();
  }
  for (std::size_t i = 0; i < b.grid_columns.size(); ++i) {
    const double even = left + static_cast<double>(right - left) * static_cast<double>(i) /
                                   static_cast<double>(decades);
    if (std::abs(b.grid_columns[i] - even) > 1.0) {
      why << "decade line " << i << " at column " << b.grid_columns[i] << ", not " << even;
      return why.str();
    }
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double t =
        (std::log10(std::max(values[i], smallest)) - decade_lo) / (decade_hi - decade_lo);
    const double end = std::max(left + 1.0, left + t * (right - left));
    // Two pixels for the values read back from CSV with three decimals and for rounding.
    if (std::abs(b.bars[i].last_column - end) > 2.0) {
      why << "bar " << i << " (" << values[i] << ") ends at column " << b.bars[i].last_column
          << ", not " << end;
      return why.str();
    }
  }
  return "";
}

}  // namespace relay::e2e

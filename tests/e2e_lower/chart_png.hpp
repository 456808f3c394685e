#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace relay::e2e {

// A latency histogram as report::write_histogram draws it, read back from its pixels by the
// palette's colours: the x axis (the longest line of kInk), the vertical percentile lines
// (kMark, down to the axis) and the bars (kAccent, standing on the axis).
struct HistogramPicture {
  bool read = false;
  int axis_left = 0;
  int axis_right = 0;
  int axis_row = 0;
  int plot_top = 0;                     // the highest row a percentile line reaches
  std::vector<int> percentile_columns;  // left to right
  struct Bar {
    int first_column = 0;
    int last_column = 0;
    int top_row = 0;
  };
  std::vector<Bar> bars;  // left to right; a percentile line through a bar does not split it
};

HistogramPicture read_histogram_png(const std::filesystem::path& png);

// What a histogram of `values_ms` with its p50 and p99 marked must show, checked against the
// picture: the two lines at p50 and p99 of one linear axis (from 0, or from the smallest value
// when one is negative: histogram.cpp's choice, which its header does not expose), a bar over every
// sample on that axis, no bar where there is no sample, and the fullest bar as high as the
// lines. Returns "" when it shows that, else what is wrong.
std::string histogram_mismatch(const HistogramPicture& picture,
                               const std::vector<double>& values_ms);

// A log-scale horizontal bar chart as report::write_bar_chart draws it, read back the same way:
// its decade grid lines (kGrid, top to bottom) and its bars (kAccent, from the axis' left end),
// top to bottom.
struct BarChartPicture {
  bool read = false;
  std::vector<int> grid_columns;  // left to right
  struct Bar {
    int first_row = 0;
    int last_row = 0;
    int last_column = 0;  // where the bar ends
  };
  int bars_left = 0;  // the column every bar starts at
  std::vector<Bar> bars;
};

BarChartPicture read_bar_chart_png(const std::filesystem::path& png);

// What a log-scale bar chart of `values` (top to bottom) must show: one decade grid
// line from the decade below the smallest value to the one above the largest, evenly spaced, the
// first where the bars start; and each bar ending where its value is on that axis (a value at
// or below 0 at its start).
std::string log_bar_chart_mismatch(const BarChartPicture& picture,
                                   const std::vector<double>& values);

}  // namespace relay::e2e

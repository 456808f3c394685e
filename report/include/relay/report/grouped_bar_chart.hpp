#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace relay::report {

// Vertical bars in groups along the x axis, one bar per series in each group, the series in the
// palette's series colours with a legend: one benchmark case per group, one method per series.
struct GroupedBarChart {
  std::string title;
  std::string value_label;                  // e.g. "ms"
  std::vector<std::string> groups;          // x axis categories
  std::vector<std::string> series;          // one colour each, named in the legend
  std::vector<std::vector<double>> values;  // values[series][group]; NaN = no bar
  int width_px = 960;
  int height_px = 540;
};

// Throws std::runtime_error when the file cannot be written.
void write_grouped_bar_chart(const std::filesystem::path& png, const GroupedBarChart& chart);

}  // namespace relay::report

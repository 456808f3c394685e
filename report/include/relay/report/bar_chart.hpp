#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace relay::report {

struct Bar {
  std::string label;
  double value = 0.0;
  double spread = 0.0;  // drawn as a whisker (e.g. standard deviation); 0 draws none
};

struct BarChartOptions {
  std::string title;
  std::string value_label;  // e.g. "ms per 1081-row transmission"
  bool log_scale = false;   // for values spanning orders of magnitude
  int width_px = 1000;
  int height_px = 600;
};

// Horizontal bars, one per entry, each annotated with its value. Throws std::runtime_error when
// the file cannot be written.
void write_bar_chart(const std::filesystem::path& png, const std::vector<Bar>& bars,
                     const BarChartOptions& options);

}  // namespace relay::report

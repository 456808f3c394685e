#pragma once

#include <vector>

namespace relay {

// What the benchmarks report about a sample: the paper's mean and variance, plus the median and
// tail that are robust on a shared, noisy machine.
struct SummaryStats {
  int count = 0;
  double mean = 0.0;
  double variance = 0.0;  // population variance, as a spread measure next to the paper's
  double stddev = 0.0;
  double min = 0.0;
  double median = 0.0;
  double p90 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

SummaryStats summarize(std::vector<double> values);
// Linear interpolation between closest ranks; `sorted` ascending, p in [0, 1]; 0 when empty.
double percentile_of_sorted(const std::vector<double>& sorted, double p);
// The same of an unsorted sample; NaN when empty, so that "no samples" cannot read as 0 ms.
double percentile(std::vector<double> values, double p);

}  // namespace relay

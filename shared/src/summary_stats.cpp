#include "relay/summary_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace relay {

double percentile_of_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const double rank = std::clamp(p, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const auto lower = static_cast<std::size_t>(rank);
  const double frac = rank - static_cast<double>(lower);
  if (lower + 1 >= sorted.size()) return sorted.back();
  return sorted[lower] + (sorted[lower + 1] - sorted[lower]) * frac;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  return percentile_of_sorted(values, p);
}

SummaryStats summarize(std::vector<double> values) {
  SummaryStats s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  s.count = static_cast<int>(values.size());
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / s.count;
  double sq = 0.0;
  for (double v : values) sq += (v - s.mean) * (v - s.mean);
  s.variance = sq / s.count;
  s.stddev = std::sqrt(s.variance);
  s.min = values.front();
  s.max = values.back();
  s.median = percentile_of_sorted(values, 0.5);
  s.p90 = percentile_of_sorted(values, 0.9);
  s.p99 = percentile_of_sorted(values, 0.99);
  return s;
}

}  // namespace relay

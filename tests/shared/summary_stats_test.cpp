#include "relay/summary_stats.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace relay {
namespace {

TEST(Percentile, InterpolatesBetweenClosestRanksOfAnUnsortedSample) {
  const std::vector<double> sample = {40.0, 10.0, 30.0, 20.0};  // sorted: 10 20 30 40
  EXPECT_DOUBLE_EQ(percentile(sample, 0.0), 10.0);
  EXPECT_DOUBLE_EQ(percentile(sample, 1.0), 40.0);
  EXPECT_DOUBLE_EQ(percentile(sample, 0.5), 25.0);       // rank 1.5
  EXPECT_DOUBLE_EQ(percentile(sample, 0.9), 37.0);       // rank 2.7
  EXPECT_DOUBLE_EQ(percentile(sample, 2.0), 40.0);       // p is clamped to [0, 1]
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));          // no sample is not 0 ms
  EXPECT_DOUBLE_EQ(percentile_of_sorted({}, 0.5), 0.0);  // the summary's documented zero
}

TEST(SummaryStats, MedianAndTailComeFromTheSamePercentile) {
  std::vector<double> sample;
  for (int i = 100; i >= 1; --i) sample.push_back(i);
  const SummaryStats s = summarize(sample);
  EXPECT_EQ(s.count, 100);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_DOUBLE_EQ(s.median, percentile(sample, 0.5));
  EXPECT_DOUBLE_EQ(s.p90, percentile(sample, 0.9));
  EXPECT_DOUBLE_EQ(s.p99, percentile(sample, 0.99));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
}

}  // namespace
}  // namespace relay

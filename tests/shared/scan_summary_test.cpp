#include "relay/scan_summary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <utility>
#include <vector>

namespace relay {
namespace {

using Values = std::vector<std::int32_t>;

// PostgreSQL's float8 for p_angle_min_rad + (n.i - 1) * p_angle_step_rad: the product is rounded
// to a double before the add (volatile keeps the compiler from fusing the two).
double sql_angle(double angle_min_rad, std::int64_t index, double angle_step_rad) {
  volatile double product = static_cast<double>(index) * angle_step_rad;
  return angle_min_rad + product;
}

// The SQL rule spelled out the SQL way: all (range, index) pairs with range >= 20, ordered by
// range then index, the first one.
ScanSummary oracle(const Values& ranges, std::int32_t start_step, double angle_min_rad,
                   double angle_step_rad) {
  ScanSummary s;
  s.points = static_cast<std::int32_t>(ranges.size());
  std::optional<std::pair<std::int32_t, std::int64_t>> best;
  for (std::int64_t i = static_cast<std::int64_t>(ranges.size()) - 1; i >= 0; --i) {
    const std::int32_t r = ranges[static_cast<std::size_t>(i)];
    if (!(r >= 20)) continue;
    s.valid_points += 1;
    const std::pair<std::int32_t, std::int64_t> candidate{r, i};
    if (!best || candidate <= *best) best = candidate;
  }
  if (best) {
    s.has_nearest = true;
    s.nearest_mm = best->first;
    s.nearest_step = static_cast<std::int32_t>(start_step + best->second);
    s.nearest_angle_rad = sql_angle(angle_min_rad, best->second, angle_step_rad);
  }
  return s;
}

void expect_same(const ScanSummary& got, const ScanSummary& want) {
  EXPECT_EQ(got.points, want.points);
  EXPECT_EQ(got.valid_points, want.valid_points);
  EXPECT_EQ(got.has_nearest, want.has_nearest);
  EXPECT_EQ(got.nearest_mm, want.nearest_mm);
  EXPECT_EQ(got.nearest_step, want.nearest_step);
  // Bit for bit, as the history queries compare summaries from C++ and SQL rows.
  EXPECT_EQ(got.nearest_angle_rad, want.nearest_angle_rad);
}

constexpr double kUrgAngleMinRad = -2.356194490192345;     // -135 degrees
constexpr double kUrgAngleStepRad = 0.004363323129985824;  // 0.25 degrees

TEST(ScanSummary, EmptyScan) {
  const ScanSummary s = summarize_scan({}, 0, kUrgAngleMinRad, kUrgAngleStepRad);
  EXPECT_EQ(s.points, 0);
  EXPECT_EQ(s.valid_points, 0);
  EXPECT_FALSE(s.has_nearest);
  EXPECT_EQ(s.nearest_mm, 0);
  EXPECT_EQ(s.nearest_step, 0);
  EXPECT_EQ(s.nearest_angle_rad, 0.0);
}

TEST(ScanSummary, AllErrorCodesHaveNoNearest) {
  Values ranges;
  for (int i = 0; i < 200; ++i) ranges.push_back(i % kMinValidRangeMm);
  ranges.push_back(-5000);
  const ScanSummary s = summarize_scan(ranges, 44, kUrgAngleMinRad, kUrgAngleStepRad);
  EXPECT_EQ(s.points, 201);
  EXPECT_EQ(s.valid_points, 0);
  EXPECT_FALSE(s.has_nearest);
  EXPECT_EQ(s.nearest_mm, 0);
  EXPECT_EQ(s.nearest_step, 0);
  EXPECT_EQ(s.nearest_angle_rad, 0.0);
}

TEST(ScanSummary, ThresholdIsTwentyInclusive) {
  const ScanSummary s = summarize_scan(Values{19, 0, 20, 21, 19}, 0, 0.0, 1.0);
  EXPECT_EQ(s.points, 5);
  EXPECT_EQ(s.valid_points, 2);
  ASSERT_TRUE(s.has_nearest);
  EXPECT_EQ(s.nearest_mm, 20);
  EXPECT_EQ(s.nearest_step, 2);
}

TEST(ScanSummary, TiesTakeTheLowestIndex) {
  const Values ranges{500, 7, 30, 40, 30, 30, 31};
  const ScanSummary s = summarize_scan(ranges, 0, 0.0, 0.5);
  EXPECT_EQ(s.valid_points, 6);
  ASSERT_TRUE(s.has_nearest);
  EXPECT_EQ(s.nearest_mm, 30);
  EXPECT_EQ(s.nearest_step, 2);
  EXPECT_EQ(s.nearest_angle_rad, 1.0);
}

TEST(ScanSummary, StepIsStartStepPlusIndex) {
  const Values ranges{900, 800, 3, 250, 700};
  for (std::int32_t start_step : {0, 1, 44, 384, -10}) {
    const ScanSummary s = summarize_scan(ranges, start_step, 0.0, 0.0);
    ASSERT_TRUE(s.has_nearest);
    EXPECT_EQ(s.nearest_mm, 250);
    EXPECT_EQ(s.nearest_step, start_step + 3);
  }
}

TEST(ScanSummary, AngleIsMinPlusIndexTimesStep) {
  Values ranges(1081, 4000);
  ranges[1080] = 100;
  const ScanSummary s = summarize_scan(ranges, 0, kUrgAngleMinRad, kUrgAngleStepRad);
  ASSERT_TRUE(s.has_nearest);
  EXPECT_EQ(s.nearest_step, 1080);
  EXPECT_EQ(s.nearest_angle_rad, sql_angle(kUrgAngleMinRad, 1080, kUrgAngleStepRad));
  // The last step of a 270-degree scan is +135 degrees, within rounding.
  EXPECT_NEAR(s.nearest_angle_rad, -kUrgAngleMinRad, 1e-12);
  // The index, not the step, scales the angle: start_step only shifts the step number.
  EXPECT_EQ(summarize_scan(ranges, 44, kUrgAngleMinRad, kUrgAngleStepRad).nearest_angle_rad,
            s.nearest_angle_rad);
}

TEST(ScanSummary, AngleIsRoundedTwiceNotFused) {
  // Find inputs where a fused multiply-add (one rounding) gives a different double than SQL's
  // multiply-then-add (two roundings), and check the summary takes SQL's.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> min_rad(-3.2, 0.0);
  std::uniform_real_distribution<double> step_rad(1e-4, 1e-2);
  std::uniform_int_distribution<int> index(1, 1080);
  int differing = 0;
  for (int trial = 0; trial < 20000 && differing < 50; ++trial) {
    const double a = min_rad(rng);
    const double b = step_rad(rng);
    const int i = index(rng);
    const double want = sql_angle(a, i, b);
    if (std::fma(static_cast<double>(i), b, a) == want) continue;
    ++differing;
    Values ranges(static_cast<std::size_t>(i) + 1, 5000);
    ranges.back() = 50;
    EXPECT_EQ(summarize_scan(ranges, 0, a, b).nearest_angle_rad, want) << a << " " << b << " " << i;
  }
  EXPECT_GT(differing, 0);
}

TEST(ScanSummary, MatchesBruteForceOnRandomScans) {
  std::mt19937 rng(424242);
  std::uniform_int_distribution<std::size_t> size(0, 1200);
  std::uniform_int_distribution<int> kind(0, 9);
  std::uniform_int_distribution<std::int32_t> error_code(0, 19);
  std::uniform_int_distribution<std::int32_t> range_mm(20, 10000);
  std::uniform_int_distribution<std::int32_t> few_ranges(20, 40);  // many ties
  std::uniform_int_distribution<std::int32_t> start_step(0, 768);
  std::uniform_real_distribution<double> angle_min(-3.2, 0.0);
  std::uniform_real_distribution<double> angle_step(1e-4, 1e-2);
  for (int scan = 0; scan < 1000; ++scan) {
    const int mode = kind(rng);
    Values ranges(size(rng));
    for (std::int32_t& r : ranges) {
      if (mode == 0) {
        r = error_code(rng);  // a blinded sensor
      } else if (mode < 4) {
        r = kind(rng) < 3 ? error_code(rng) : few_ranges(rng);
      } else {
        r = kind(rng) < 1 ? error_code(rng) : range_mm(rng);
      }
    }
    const std::int32_t step0 = start_step(rng);
    const double a = angle_min(rng);
    const double b = angle_step(rng);
    SCOPED_TRACE(scan);
    expect_same(summarize_scan(ranges, step0, a, b), oracle(ranges, step0, a, b));
  }
}

}  // namespace
}  // namespace relay

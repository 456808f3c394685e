#include "relay/lower/checked_time.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "relay/lower/number_text.hpp"
#include "test_times.hpp"

namespace relay::lower {
namespace {

using test::at_us;

using std::chrono::microseconds;
using std::chrono::milliseconds;
using std::chrono::steady_clock;

constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();

TEST(CheckedTime, DifferencesThatDoNotFitAreEmptyNotWrapped) {
  EXPECT_EQ(checked_difference(at_us(5), at_us(3)), microseconds(2));
  EXPECT_EQ(checked_difference(at_us(kMax), at_us(0)), microseconds(kMax));
  EXPECT_FALSE(checked_difference(at_us(kMax), at_us(-1)));
  EXPECT_FALSE(checked_difference(at_us(kMin), at_us(1)));
  EXPECT_FALSE(checked_difference(at_us(kMax), at_us(kMin)));
  // 294000 AD minus 4713 BC: the lease-bypass row of issue 10.
  EXPECT_FALSE(checked_difference(at_us(9215576668800000000), at_us(-210863520000000000)));
}

// The lease deadline used to be steady_clock::now() + (expires_at - db_now) in nanoseconds: a
// row expiring in 294000 AD overflowed it into the past or far future. Now it is clamped.
TEST(CheckedTime, TheLeaseIsClampedToTheLongestLifetimeWhateverTheTimes) {
  const microseconds max = milliseconds(10000);
  const TimePoint now = at_us(1'800'000'000'000'000);
  EXPECT_EQ(lease_remaining(now + milliseconds(300), now, max), milliseconds(300));
  EXPECT_EQ(lease_remaining(now + milliseconds(30000), now, max), max);
  EXPECT_EQ(lease_remaining(now - milliseconds(1), now, max), microseconds(0));
  EXPECT_EQ(lease_remaining(at_us(9215576668800000000), now, max), max);
  EXPECT_EQ(lease_remaining(at_us(kMax), at_us(kMin), max), max);
  EXPECT_EQ(lease_remaining(at_us(kMin), at_us(kMax), max), microseconds(0));
  EXPECT_EQ(lease_remaining(at_us(kMax), now, microseconds(-5)), microseconds(0));

  const auto start = steady_clock::now();
  EXPECT_EQ(deadline_after(start, milliseconds(300)) - start, milliseconds(300));
  EXPECT_EQ(deadline_after(start, microseconds(kMax)), steady_clock::time_point::max());
  EXPECT_EQ(deadline_after(start, microseconds(kMin)), steady_clock::time_point::min());
  EXPECT_EQ(deadline_after(steady_clock::time_point::max(), milliseconds(1)),
            steady_clock::time_point::max());
}

TEST(NumberText, ParsesWhatPostgresSendsAndNothingElse) {
  EXPECT_EQ(parse_int64("1700000000123456"), 1700000000123456);
  EXPECT_EQ(parse_int64("-210863520000000000"), -210863520000000000);
  EXPECT_EQ(parse_int64("9223372036854775807"), kMax);
  EXPECT_EQ(parse_int64("-9223372036854775808"), kMin);
  for (const char* bad :
       {"", "Infinity", "-Infinity", "NaN", "9224317929600000000", "9223372036854775808",
        "-9223372036854775809", "1.5", "1e6", " 1", "1 ", "+1", "0x10"}) {
    EXPECT_FALSE(parse_int64(bad)) << bad;
  }
  EXPECT_TRUE(std::isnan(parse_float8("NaN").value()));
  EXPECT_EQ(parse_float8("Infinity"), std::numeric_limits<double>::infinity());
  EXPECT_EQ(parse_float8("-Infinity"), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(parse_float8("0.6000001"), 0.6000001);
  EXPECT_EQ(parse_float8("1e+308"), 1e308);
  EXPECT_EQ(parse_float8("-0"), 0.0);
  for (const char* bad : {"", "fast", "1e400", "0.1 ", "+1", "0,5"}) {
    EXPECT_FALSE(parse_float8(bad)) << bad;
  }
}

TEST(NumberText, FormatsTheShortestExactText) {
  EXPECT_EQ(format_number(0.6), "0.6");
  EXPECT_EQ(format_number(0.6000001), "0.6000001");
  EXPECT_EQ(format_number(0.6000000000000001), "0.6000000000000001");
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(format_ms(500'001), "500.001 ms");
  EXPECT_EQ(format_ms(500'000), "500 ms");
  EXPECT_EQ(format_ms(-1'500), "-1.5 ms");
  EXPECT_EQ(format_ms(kMin), "-9223372036854775.808 ms");
}

}  // namespace
}  // namespace relay::lower

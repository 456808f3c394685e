#include "relay/scan_packing.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace relay {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Values = std::vector<std::int32_t>;

constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();

// A laser scan as the sensor reports it: a surface whose distance drifts smoothly, a few mm of
// noise, depth edges where one object ends and another begins, and runs of error codes (0..19)
// where nothing returned.
Values realistic_scan(std::mt19937& rng, std::size_t n, double edges_per_scan,
                      double error_runs_per_scan) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> noise_mm(-8, 8);
  std::uniform_int_distribution<int> level_mm(300, 9000);
  std::uniform_int_distribution<int> error_code(0, 19);
  std::uniform_int_distribution<int> error_run(1, 6);
  Values out;
  out.reserve(n);
  double level = level_mm(rng);
  double slope = (unit(rng) - 0.5) * 6.0;
  int errors_left = 0;
  int code = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (unit(rng) < edges_per_scan / static_cast<double>(n)) {
      level = level_mm(rng);
      slope = (unit(rng) - 0.5) * 6.0;
    }
    level = std::clamp(level + slope, 20.0, 10000.0);
    if (errors_left == 0 && unit(rng) < error_runs_per_scan / static_cast<double>(n)) {
      errors_left = error_run(rng);
      code = error_code(rng);
    }
    if (errors_left > 0) {
      --errors_left;
      out.push_back(code);
      continue;
    }
    out.push_back(std::clamp(static_cast<int>(level) + noise_mm(rng), 20, 10000));
  }
  return out;
}

// The spec's encoder written out independently (a different shape from the library's): the tag
// is chosen by the deltas' range, not by their zigzag codes.
Bytes reference_pack(const Values& values) {
  std::vector<std::int64_t> deltas;
  std::int64_t previous = 0;
  for (std::int32_t v : values) {
    deltas.push_back(std::int64_t{v} - previous);
    previous = v;
  }
  const bool tag1 = std::all_of(deltas.begin(), deltas.end(),
                                [](std::int64_t d) { return d >= -32768 && d <= 32767; });
  Bytes out;
  if (tag1) {
    out.push_back(1);
    Bytes low;
    for (std::int64_t d : deltas) {
      const std::int64_t z = d >= 0 ? 2 * d : -2 * d - 1;
      out.push_back(static_cast<std::uint8_t>(z / 256));
      low.push_back(static_cast<std::uint8_t>(z % 256));
    }
    out.insert(out.end(), low.begin(), low.end());
  } else {
    out.push_back(2);
    for (std::int32_t v : values) {
      const std::uint32_t u = v < 0 ? static_cast<std::uint32_t>(std::int64_t{v} + (1LL << 32))
                                    : static_cast<std::uint32_t>(v);
      for (int shift = 24; shift >= 0; shift -= 8) {
        out.push_back(static_cast<std::uint8_t>((u >> shift) % 256));
      }
    }
  }
  return out;
}

// Tag-1 bytes straight from zigzag codes, for inputs no packer would write.
Bytes tag1_from_codes(const std::vector<std::uint16_t>& codes) {
  Bytes out{1};
  for (std::uint16_t z : codes) out.push_back(static_cast<std::uint8_t>(z >> 8));
  for (std::uint16_t z : codes) out.push_back(static_cast<std::uint8_t>(z & 0xFF));
  return out;
}

void expect_round_trip(const Values& values) {
  const Bytes packed = pack_scan_values(values);
  EXPECT_EQ(packed, reference_pack(values));
  const auto unpacked = unpack_scan_values(packed);
  ASSERT_TRUE(unpacked.has_value());
  EXPECT_EQ(*unpacked, values);
}

// Hand-worked from the spec:
//   {20, 25, 18}: d = 20, 5, -7; z = 40, 10, 13 (= 0x28, 0x0A, 0x0D), all high bytes 0
//     -> 01 | 00 00 00 | 28 0A 0D
//   {1000, -1000}: d = 1000, -2000; z = 2000 (0x07D0), 3999 (0x0F9F)
//     -> 01 | 07 0F | D0 9F
//   {32767, -1}: d = 32767, -32768; z = 65534 (0xFFFE), 65535 (0xFFFF), the largest tag-1 codes
//     -> 01 | FF FF | FE FF
//   {5}: d = 5, z = 10 -> 01 | 00 | 0A
//   {}: -> 01
TEST(ScanPacking, HandWorkedDelta16Bytes) {
  EXPECT_EQ(pack_scan_values(Values{20, 25, 18}),
            (Bytes{0x01, 0x00, 0x00, 0x00, 0x28, 0x0A, 0x0D}));
  EXPECT_EQ(pack_scan_values(Values{1000, -1000}), (Bytes{0x01, 0x07, 0x0F, 0xD0, 0x9F}));
  EXPECT_EQ(pack_scan_values(Values{32767, -1}), (Bytes{0x01, 0xFF, 0xFF, 0xFE, 0xFF}));
  EXPECT_EQ(pack_scan_values(Values{5}), (Bytes{0x01, 0x00, 0x0A}));
  EXPECT_EQ(pack_scan_values(Values{}), (Bytes{0x01}));
}

// Hand-worked from the spec:
//   {0, 40000}: d = 40000, z = 80000 >= 65536 -> raw32: 02 | 00 00 00 00 | 00 00 9C 40
//   {-1, INT32_MIN}: d = -1 (z = 1) then -2147483647 (z = 4294967293) -> 02 | FF FF FF FF |
//     80 00 00 00
//   {32768}: z = 65536, one past the limit -> 02 | 00 00 80 00
TEST(ScanPacking, HandWorkedRaw32Bytes) {
  EXPECT_EQ(pack_scan_values(Values{0, 40000}),
            (Bytes{0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x9C, 0x40}));
  EXPECT_EQ(pack_scan_values(Values{-1, kMin}),
            (Bytes{0x02, 0xFF, 0xFF, 0xFF, 0xFF, 0x80, 0x00, 0x00, 0x00}));
  EXPECT_EQ(pack_scan_values(Values{32768}), (Bytes{0x02, 0x00, 0x00, 0x80, 0x00}));
}

TEST(ScanPacking, HandWorkedBytesUnpack) {
  EXPECT_EQ(unpack_scan_values(Bytes{0x01, 0x00, 0x00, 0x00, 0x28, 0x0A, 0x0D}),
            (Values{20, 25, 18}));
  EXPECT_EQ(unpack_scan_values(Bytes{0x01, 0x07, 0x0F, 0xD0, 0x9F}), (Values{1000, -1000}));
  EXPECT_EQ(unpack_scan_values(Bytes{0x02, 0xFF, 0xFF, 0xFF, 0xFF, 0x80, 0x00, 0x00, 0x00}),
            (Values{-1, kMin}));
  EXPECT_EQ(unpack_scan_values(Bytes{0x01}), Values{});
}

TEST(ScanPacking, EmptySingleAndAllZero) {
  expect_round_trip({});
  expect_round_trip({0});
  expect_round_trip({20});
  expect_round_trip({-20});
  expect_round_trip(Values(1081, 0));
  // All deltas 0: the tag, then 2n zero bytes.
  Bytes all_zero(1 + 2 * 1081, 0x00);
  all_zero[0] = 0x01;
  EXPECT_EQ(pack_scan_values(Values(1081, 0)), all_zero);
}

TEST(ScanPacking, ExtremesPickRaw32) {
  for (const Values& values : {Values{kMin}, Values{kMax}, Values{kMin, kMax}, Values{kMax, kMin},
                               Values{0, kMax, 0}, Values{20, 25, kMin, 18}}) {
    const Bytes packed = pack_scan_values(values);
    ASSERT_FALSE(packed.empty());
    EXPECT_EQ(packed[0], 2);
    EXPECT_EQ(packed.size(), 1 + 4 * values.size());
    expect_round_trip(values);
  }
}

TEST(ScanPacking, ZigzagLimitIsTheTagBoundary) {
  // Deltas of exactly +32767 and -32768 (z = 65534, 65535) still fit 16 bits.
  for (const Values& values :
       {Values{32767}, Values{-32768}, Values{1000, 1000 + 32767, 1000 + 32767 - 32768},
        Values{5000, 5000 - 32768, 5000 - 32768 + 32767}}) {
    const Bytes packed = pack_scan_values(values);
    EXPECT_EQ(packed[0], 1);
    EXPECT_EQ(packed.size(), 1 + 2 * values.size());
    expect_round_trip(values);
  }
  // One past (z = 65536, 65537) does not.
  for (const Values& values : {Values{32768}, Values{-32769}, Values{1000, 1000 + 32768},
                               Values{1000, 1000 - 32769}, Values{20, 25, 18, 18 + 32768}}) {
    const Bytes packed = pack_scan_values(values);
    EXPECT_EQ(packed[0], 2);
    EXPECT_EQ(packed.size(), 1 + 4 * values.size());
    expect_round_trip(values);
  }
}

TEST(ScanPacking, Delta16ReachesBothInt32Ends) {
  // 65536 steps of -32768 land exactly on INT32_MIN: every delta fits, so this is tag 1.
  Values down(65536);
  for (std::size_t i = 0; i < down.size(); ++i) {
    down[i] = static_cast<std::int32_t>(-32768LL * static_cast<std::int64_t>(i + 1));
  }
  ASSERT_EQ(down.back(), kMin);
  EXPECT_EQ(pack_scan_values(down)[0], 1);
  expect_round_trip(down);

  // 65538 steps of +32767 then +1 land on INT32_MAX.
  Values up(65539);
  for (std::size_t i = 0; i + 1 < up.size(); ++i) {
    up[i] = static_cast<std::int32_t>(32767LL * static_cast<std::int64_t>(i + 1));
  }
  up.back() = up[up.size() - 2] + 1;
  ASSERT_EQ(up.back(), kMax);
  EXPECT_EQ(pack_scan_values(up)[0], 1);
  expect_round_trip(up);
}

TEST(ScanPacking, RandomRealisticScansRoundTrip) {
  std::mt19937 rng(20240610);
  std::uniform_int_distribution<std::size_t> size(0, 1500);
  for (int scan = 0; scan < 400; ++scan) {
    const Values values = realistic_scan(rng, size(rng), 40.0, 40.0);
    SCOPED_TRACE(scan);
    const Bytes packed = pack_scan_values(values);
    // Ranges 0..10000 are never more than 32767 apart.
    EXPECT_EQ(packed[0], 1);
    expect_round_trip(values);
  }
}

TEST(ScanPacking, RandomArbitraryValuesRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::int32_t> any(kMin, kMax);
  std::uniform_int_distribution<std::int32_t> near(-32768, 32767);
  std::uniform_int_distribution<std::size_t> size(0, 64);
  std::uniform_int_distribution<int> mode(0, 3);
  int tag1 = 0;
  int tag2 = 0;
  for (int scan = 0; scan < 2000; ++scan) {
    Values values(size(rng));
    const int m = mode(rng);
    // Mode 1 starts at 0 so every delta fits tag 1; modes 2 and 3 start far out.
    std::int64_t walk = m == 1 ? 0 : any(rng) / 2;
    for (std::int32_t& v : values) {
      if (m == 0) {
        v = any(rng);
      } else {
        // Random walks with deltas around the limit, clamped to int32, exercise both tags.
        walk = std::clamp<std::int64_t>(walk + near(rng) * (m == 3 ? 2 : 1), kMin, kMax);
        v = static_cast<std::int32_t>(walk);
      }
    }
    SCOPED_TRACE(scan);
    const Bytes packed = pack_scan_values(values);
    (packed[0] == 1 ? tag1 : tag2) += 1;
    expect_round_trip(values);
  }
  EXPECT_GT(tag1, 100);
  EXPECT_GT(tag2, 100);
}

TEST(ScanPacking, RealisticScanHasAMostlyZeroHighBytePlane) {
  std::mt19937 rng(1081);
  for (int scan = 0; scan < 50; ++scan) {
    SCOPED_TRACE(scan);
    const Values values = realistic_scan(rng, 1081, 8.0, 8.0);
    const Bytes packed = pack_scan_values(values);
    ASSERT_EQ(packed.size(), 2163u);
    EXPECT_EQ(packed[0], 1);
    const auto zero_high =
        std::count(packed.begin() + 1, packed.begin() + 1 + 1081, std::uint8_t{0});
    EXPECT_GT(static_cast<double>(zero_high), 0.9 * 1081) << zero_high << " of 1081";
    EXPECT_EQ(unpack_scan_values(packed), values);
  }
}

TEST(ScanPacking, MalformedIsNullopt) {
  EXPECT_EQ(unpack_scan_values(Bytes{}), std::nullopt);
  // Unknown tags, with lengths that would be valid for tag 1 and tag 2.
  for (std::uint8_t tag : {0, 3, 4, 0x7F, 0x80, 0xFF}) {
    EXPECT_EQ(unpack_scan_values(Bytes{tag}), std::nullopt) << int{tag};
    EXPECT_EQ(unpack_scan_values(Bytes{tag, 0, 0}), std::nullopt) << int{tag};
    EXPECT_EQ(unpack_scan_values(Bytes{tag, 0, 0, 0, 0}), std::nullopt) << int{tag};
  }
  // Tag 1 needs 1 + 2n bytes.
  for (std::size_t length : {2, 4, 6, 2164}) {
    Bytes b(length, 0);
    b[0] = 1;
    EXPECT_EQ(unpack_scan_values(b), std::nullopt) << length;
  }
  // Tag 2 needs 1 + 4n bytes.
  for (std::size_t length : {2, 3, 4, 6, 7, 8, 4326}) {
    Bytes b(length, 0);
    b[0] = 2;
    EXPECT_EQ(unpack_scan_values(b), std::nullopt) << length;
  }
  // A valid packing with one byte cut off or added.
  std::mt19937 rng(3);
  const Bytes good = pack_scan_values(realistic_scan(rng, 1081, 8.0, 8.0));
  EXPECT_EQ(unpack_scan_values(std::span(good).first(good.size() - 1)), std::nullopt);
  Bytes longer = good;
  longer.push_back(0);
  EXPECT_EQ(unpack_scan_values(longer), std::nullopt);
  const Bytes raw = pack_scan_values(Values{0, kMax, kMin});
  EXPECT_EQ(unpack_scan_values(std::span(raw).first(raw.size() - 1)), std::nullopt);
}

TEST(ScanPacking, Delta16SumLeavingInt32IsNullopt) {
  // Just above INT32_MAX: 65538 deltas of +32767 reach INT32_MAX - 1, +1 reaches INT32_MAX
  // (fine), one more +1 does not fit.
  std::vector<std::uint16_t> up(65538, 65534);
  up.push_back(2);
  ASSERT_EQ(unpack_scan_values(tag1_from_codes(up))->back(), kMax);
  up.push_back(2);
  EXPECT_EQ(unpack_scan_values(tag1_from_codes(up)), std::nullopt);

  // Just below INT32_MIN: 65536 deltas of -32768 reach INT32_MIN, one more -1 does not fit.
  std::vector<std::uint16_t> down(65536, 65535);
  ASSERT_EQ(unpack_scan_values(tag1_from_codes(down))->back(), kMin);
  down.push_back(1);
  EXPECT_EQ(unpack_scan_values(tag1_from_codes(down)), std::nullopt);

  // Leaving int32 and coming back is still malformed: every prefix sum is a value.
  std::vector<std::uint16_t> excursion(65538, 65534);
  excursion.push_back(4);      // +2: INT32_MAX + 1
  excursion.push_back(65535);  // -32768: back inside
  EXPECT_EQ(unpack_scan_values(tag1_from_codes(excursion)), std::nullopt);
}

TEST(ScanPacking, Raw32AcceptsValuesTag1CouldHold) {
  // Not what the packer writes, but not malformed per the spec: hand-made rows may carry it.
  EXPECT_EQ(unpack_scan_values(Bytes{0x02}), Values{});
  EXPECT_EQ(unpack_scan_values(Bytes{0x02, 0x00, 0x00, 0x00, 0x14, 0xFF, 0xFF, 0xFF, 0xEC}),
            (Values{20, -20}));
}

}  // namespace
}  // namespace relay

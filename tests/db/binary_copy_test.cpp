#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "relay/db/binary_copy_writer.hpp"
#include "relay/time_text.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

constexpr const char* kCreate =
    "CREATE TABLE every_type (id integer PRIMARY KEY, i2 smallint, i4 integer, i8 bigint, "
    "f8 double precision, b boolean, t timestamptz, s text, v varchar(50), raw bytea, "
    "ints integer[], floats double precision[])";
constexpr const char* kCopy =
    "COPY every_type (id, i2, i4, i8, f8, b, t, s, v, raw, ints, floats) FROM STDIN "
    "(FORMAT binary)";
constexpr int kColumns = 12;

// One row of every_type as this test writes it; `null_all` writes NULL in every column but id.
struct Row {
  std::int32_t id = 0;
  std::int16_t i2 = 0;
  std::int32_t i4 = 0;
  std::int64_t i8 = 0;
  double f8 = 0.0;
  bool b = false;
  std::int64_t t_pg_us = 0;
  std::string s;
  std::string v;
  std::vector<std::uint8_t> raw;
  std::vector<std::int32_t> ints;
  std::vector<double> floats;
  bool null_all = false;
};

void write_row(db::BinaryCopyWriter& copy, const Row& r) {
  copy.int4(r.id);
  if (r.null_all) {
    for (int i = 1; i < kColumns; ++i) copy.null();
  } else {
    copy.int2(r.i2).int4(r.i4).int8(r.i8).float8(r.f8).boolean(r.b).timestamptz_pg_us(r.t_pg_us);
    copy.text(r.s).text(r.v).bytea(r.raw).int4_array(r.ints).float8_array(r.floats);
  }
  copy.end_row();
}

class BinaryCopy : public ::testing::Test {
 protected:
  BinaryCopy() : conn_(database_.connect()) {
    conn_.exec(kCreate);
    // Text output in UTC, floats in their shortest exact form, for exact comparisons below.
    conn_.exec("SET TimeZone = 'UTC'");
    conn_.exec("SET extra_float_digits = 1");
  }

  std::string text(const std::string& sql) { return std::string(conn_.exec(sql).text(0, 0)); }
  std::int64_t count() { return conn_.exec("SELECT count(*) FROM every_type").int64(0, 0); }

  testing::TestDatabase database_{false};
  db::Connection conn_;
};

TEST_F(BinaryCopy, IntegersRoundTripIncludingExtremesAndNegatives) {
  const std::vector<std::int64_t> i8s = {0,
                                         -1,
                                         1,
                                         std::numeric_limits<std::int64_t>::min(),
                                         std::numeric_limits<std::int64_t>::max(),
                                         -123456789012};
  const std::vector<std::int32_t> i4s = {0,
                                         -1,
                                         1,
                                         std::numeric_limits<std::int32_t>::min(),
                                         std::numeric_limits<std::int32_t>::max(),
                                         -70000};
  const std::vector<std::int16_t> i2s = {0,
                                         -1,
                                         1,
                                         std::numeric_limits<std::int16_t>::min(),
                                         std::numeric_limits<std::int16_t>::max(),
                                         -300};
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    for (std::size_t i = 0; i < i8s.size(); ++i) {
      Row r;
      r.id = static_cast<std::int32_t>(i);
      r.i2 = i2s[i];
      r.i4 = i4s[i];
      r.i8 = i8s[i];
      r.b = i % 2 == 1;
      write_row(copy, r);
    }
    EXPECT_EQ(copy.finish(), static_cast<std::int64_t>(i8s.size()));
  }
  db::Result r = conn_.exec("SELECT i2, i4, i8, b FROM every_type ORDER BY id");
  ASSERT_EQ(r.rows(), static_cast<int>(i8s.size()));
  for (int i = 0; i < r.rows(); ++i) {
    EXPECT_EQ(r.int64(i, 0), i2s[i]) << i;
    EXPECT_EQ(r.int64(i, 1), i4s[i]) << i;
    EXPECT_EQ(r.int64(i, 2), i8s[i]) << i;
    EXPECT_EQ(r.text(i, 3), i % 2 == 1 ? "t" : "f") << i;
  }
}

TEST_F(BinaryCopy, Float8KeepsEveryBitIncludingInfinitiesNanAndNegativeZero) {
  const std::vector<double> values = {0.1 + 0.2,
                                      -0.0,
                                      -2.356194490192345,
                                      0.004363323129985824,
                                      std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::max(),
                                      -std::numeric_limits<double>::max(),
                                      std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::quiet_NaN()};
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    for (std::size_t i = 0; i < values.size(); ++i) {
      Row r;
      r.id = static_cast<std::int32_t>(i);
      r.f8 = values[i];
      write_row(copy, r);
    }
    copy.finish();
  }
  db::Result r = conn_.exec("SELECT f8, f8::text FROM every_type ORDER BY id");
  ASSERT_EQ(r.rows(), static_cast<int>(values.size()));
  for (int i = 0; i < r.rows(); ++i) {
    const double back = r.float64(i, 0);
    if (std::isnan(values[i])) {
      EXPECT_EQ(r.text(i, 1), "NaN");
    } else {
      EXPECT_EQ(back, values[i]) << r.text(i, 1);
      EXPECT_EQ(std::signbit(back), std::signbit(values[i])) << r.text(i, 1);
    }
  }
  EXPECT_EQ(text("SELECT string_agg(f8::text, ',' ORDER BY id) FROM every_type WHERE id >= 7"),
            "Infinity,-Infinity,NaN");
}

TEST_F(BinaryCopy, TimestamptzAroundThePostgresEpochAndInfinities) {
  struct Case {
    std::int64_t pg_us;
    std::string server_text;  // how the server prints it in UTC
  };
  const std::vector<Case> cases = {
      {0, "2000-01-01 00:00:00+00"},
      {-1, "1999-12-31 23:59:59.999999+00"},
      {1, "2000-01-01 00:00:00.000001+00"},
      {-db::BinaryCopyWriter::kPgEpochOffsetUs, "1970-01-01 00:00:00+00"},
      {-db::BinaryCopyWriter::kPgEpochOffsetUs - 1, "1969-12-31 23:59:59.999999+00"},
      {std::numeric_limits<std::int64_t>::max(), "infinity"},
      {std::numeric_limits<std::int64_t>::min(), "-infinity"},
  };
  // And ordinary Unix-epoch time points through the TimePoint overload.
  const TimePoint now = now_us();
  const TimePoint unix_epoch{};
  const TimePoint before_2000{
      std::chrono::microseconds(db::BinaryCopyWriter::kPgEpochOffsetUs - 1)};
  const std::vector<TimePoint> points = {now, unix_epoch, before_2000};
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    std::int32_t id = 0;
    for (const Case& c : cases) {
      Row r;
      r.id = id++;
      r.t_pg_us = c.pg_us;
      write_row(copy, r);
    }
    for (const TimePoint& p : points) {
      copy.int4(id++);
      copy.int2(0).int4(0).int8(0).float8(0).boolean(false).timestamptz(p);
      copy.text("").text("").bytea({}).int4_array({}).float8_array({});
      copy.end_row();
    }
    copy.finish();
  }
  db::Result r = conn_.exec("SELECT t::text FROM every_type ORDER BY id");
  ASSERT_EQ(r.rows(), static_cast<int>(cases.size() + points.size()));
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(r.text(static_cast<int>(i), 0), cases[i].server_text) << cases[i].pg_us;
  }
  // The server agrees with the text form the text COPY path writes for the same instant.
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::int32_t id = static_cast<std::int32_t>(cases.size() + i);
    EXPECT_EQ(conn_
                  .exec("SELECT t = $1::timestamptz FROM every_type WHERE id = $2",
                        db::Params().add(to_timestamptz(points[i])).add(id))
                  .text(0, 0),
              "t")
        << to_timestamptz(points[i]);
  }
}

TEST_F(BinaryCopy, TextAndByteaCarryEveryByteUnescaped) {
  Row awkward;
  awkward.id = 1;
  awkward.s = "tab\there\nnewline\r \\backslash \\N \"quote\" é ☃";
  awkward.v = "\\.";  // the text format's end-of-data marker means nothing in binary
  for (int i = 0; i < 256; ++i) awkward.raw.push_back(static_cast<std::uint8_t>(i));
  Row empty;
  empty.id = 2;  // empty text and an empty bytea are values, not NULL
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    write_row(copy, awkward);
    write_row(copy, empty);
    copy.finish();
  }
  db::Result r = conn_.exec(
      "SELECT s, v, encode(raw, 'hex'), octet_length(raw), s IS NULL, raw IS NULL "
      "FROM every_type ORDER BY id");
  ASSERT_EQ(r.rows(), 2);
  EXPECT_EQ(r.text(0, 0), awkward.s);
  EXPECT_EQ(r.text(0, 1), awkward.v);
  std::string hex;
  for (int i = 0; i < 256; ++i) {
    static const char* kDigits = "0123456789abcdef";
    hex += kDigits[i >> 4];
    hex += kDigits[i & 15];
  }
  EXPECT_EQ(r.text(0, 2), hex);
  EXPECT_EQ(r.int64(0, 3), 256);
  EXPECT_EQ(r.text(1, 0), "");
  EXPECT_EQ(r.int64(1, 3), 0);
  EXPECT_EQ(r.text(1, 4), "f");
  EXPECT_EQ(r.text(1, 5), "f");
}

TEST_F(BinaryCopy, ArraysIncludingEmptyAndExtremeElements) {
  Row full;
  full.id = 1;
  full.ints = {1, -2, 0, std::numeric_limits<std::int32_t>::max(),
               std::numeric_limits<std::int32_t>::min()};
  full.floats = {1.5, -0.25, std::numeric_limits<double>::infinity()};
  Row empty;
  empty.id = 2;
  Row scan;
  scan.id = 3;
  for (int i = 0; i < 1081; ++i) scan.ints.push_back(1000 + (i * 37) % 5000);
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    write_row(copy, full);
    write_row(copy, empty);
    write_row(copy, scan);
    copy.finish();
  }
  db::Result r = conn_.exec(
      "SELECT ints::text, floats::text, array_ndims(ints), array_lower(ints, 1), "
      "cardinality(ints), ints = '{}'::integer[], (SELECT sum(x) FROM unnest(ints) x) "
      "FROM every_type ORDER BY id");
  ASSERT_EQ(r.rows(), 3);
  EXPECT_EQ(r.text(0, 0), "{1,-2,0,2147483647,-2147483648}");
  EXPECT_EQ(r.text(0, 1), "{1.5,-0.25,Infinity}");
  EXPECT_EQ(r.int64(0, 2), 1);
  EXPECT_EQ(r.int64(0, 3), 1);
  // The empty array is '{}' (no dimensions), equal to the literal, not NULL.
  EXPECT_EQ(r.text(1, 0), "{}");
  EXPECT_EQ(r.text(1, 1), "{}");
  EXPECT_TRUE(r.is_null(1, 2));
  EXPECT_EQ(r.int64(1, 4), 0);
  EXPECT_EQ(r.text(1, 5), "t");
  std::int64_t sum = 0;
  for (std::int32_t v : scan.ints) sum += v;
  EXPECT_EQ(r.int64(2, 4), 1081);
  EXPECT_EQ(r.int64(2, 6), sum);
}

TEST_F(BinaryCopy, NullsInEveryColumn) {
  Row nulls;
  nulls.id = 1;
  nulls.null_all = true;
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    write_row(copy, nulls);
    copy.finish();
  }
  EXPECT_EQ(text("SELECT num_nulls(i2, i4, i8, f8, b, t, s, v, raw, ints, floats) FROM every_type"),
            "11");
}

TEST_F(BinaryCopy, WrongFieldCountAbortsAndStoresNothing) {
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    Row ok;
    ok.id = 1;
    write_row(copy, ok);
    copy.int4(2).int2(0);
    EXPECT_THROW(copy.end_row(), db::DbError);
  }
  EXPECT_EQ(count(), 0);
  // The connection is usable afterwards.
  EXPECT_EQ(text("SELECT 1"), "1");
}

TEST_F(BinaryCopy, AValueOfTheWrongWidthIsRefusedByTheServerAndNothingIsStored) {
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    Row ok;
    ok.id = 1;
    write_row(copy, ok);
    // An int8 where the server expects the four bytes of an integer.
    copy.int4(2).int2(0).int8(5);
    for (int i = 3; i < kColumns; ++i) copy.null();
    copy.end_row();
    EXPECT_THROW(copy.finish(), db::DbError);
  }
  EXPECT_EQ(count(), 0);
  EXPECT_EQ(text("SELECT 1"), "1");
}

TEST_F(BinaryCopy, ATextCopyStatementIsRefused) {
  EXPECT_THROW(db::BinaryCopyWriter(conn_, "COPY every_type (id) FROM STDIN", 1), db::DbError);
  EXPECT_EQ(text("SELECT 1"), "1");
  EXPECT_EQ(count(), 0);
}

TEST_F(BinaryCopy, ManyRowsSpanSeveralBuffers) {
  constexpr int kRows = 3000;  // over 1 MB with the scan-sized arrays: several flushes
  std::int64_t sum = 0;
  {
    db::BinaryCopyWriter copy(conn_, kCopy, kColumns);
    std::vector<std::int32_t> ranges(1081);
    for (int id = 0; id < kRows; ++id) {
      for (std::size_t i = 0; i < ranges.size(); ++i) {
        ranges[i] = static_cast<std::int32_t>(id + i);
        sum += ranges[i];
      }
      Row r;
      r.id = id;
      r.ints = ranges;
      write_row(copy, r);
    }
    EXPECT_EQ(copy.rows_written(), kRows);
    EXPECT_EQ(copy.finish(), kRows);
  }
  EXPECT_EQ(count(), kRows);
  EXPECT_EQ(conn_.exec("SELECT sum(x) FROM every_type, unnest(ints) x").int64(0, 0), sum);
}

}  // namespace
}  // namespace relay

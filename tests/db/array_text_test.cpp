// db::ArrayText and db::parse_array: PostgreSQL's array text, on its own and against the server.
#include "relay/db/array_text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "relay/db/params.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

using db::ArrayTextError;
using db::format_array;
using db::parse_array;
using db::parse_array_with_nulls;

TEST(ArrayText, WritesIntegersFloatsTextAndNulls) {
  EXPECT_EQ(format_array(std::vector<std::int32_t>{1, -2, 3}), "{1,-2,3}");
  EXPECT_EQ(format_array(std::vector<std::int32_t>{}), "{}");
  EXPECT_EQ(format_array(std::vector<std::int64_t>{std::numeric_limits<std::int64_t>::min(), 0}),
            "{-9223372036854775808,0}");
  EXPECT_EQ(format_array(std::vector<double>{0.5, -1e-300, 3}), "{0.5,-1e-300,3}");
  // float8out's spellings, not to_chars' "nan" and "inf".
  EXPECT_EQ(format_array(std::vector<double>{std::nan(""), -std::nan(""),
                                             std::numeric_limits<double>::infinity(),
                                             -std::numeric_limits<double>::infinity()}),
            "{NaN,NaN,Infinity,-Infinity}");
  // Text is always quoted: NULL as text, the empty string, separators and escapes survive.
  EXPECT_EQ(format_array(std::vector<std::string>{"a b", "NULL", "", "{,}", "q\"b\\"}),
            R"({"a b","NULL","","{,}","q\"b\\"})");
  EXPECT_EQ(format_array(std::vector<std::optional<std::string>>{"x", std::nullopt}),
            R"({"x",NULL})");
  db::ArrayText built;
  built.add(7).add(std::optional<std::int64_t>()).add(2.5).add("t");
  EXPECT_EQ(built.size(), 4u);
  EXPECT_EQ(built.str(), R"({7,NULL,2.5,"t"})");
}

TEST(ArrayText, ReadsWhatItWrites) {
  const std::vector<std::int32_t> ints = {0, -1, std::numeric_limits<std::int32_t>::max(),
                                          std::numeric_limits<std::int32_t>::min()};
  EXPECT_EQ(parse_array<std::int32_t>(format_array(ints)), ints);
  const std::vector<std::int64_t> longs = {std::numeric_limits<std::int64_t>::max(), 5};
  EXPECT_EQ(parse_array<std::int64_t>(format_array(longs)), longs);
  const std::vector<double> floats = {0.1, 1.0 / 3.0, -2.5e300, 5e-324, 0.0};
  EXPECT_EQ(parse_array<double>(format_array(floats)), floats);
  const std::vector<std::string> texts = {"a b", "NULL", "", "{,}", "q\"b\\", "é\ttab\n"};
  EXPECT_EQ(parse_array<std::string>(format_array(texts)), texts);
  const std::vector<std::optional<std::string>> nullable = {"x", std::nullopt, "NULL"};
  EXPECT_EQ(parse_array_with_nulls<std::string>(format_array(nullable)), nullable);
  EXPECT_TRUE(parse_array<std::int32_t>("{}").empty());
  EXPECT_TRUE(parse_array<std::string>("{}").empty());

  const std::vector<double> special = parse_array<double>("{NaN,Infinity,-Infinity,inf,-INF}");
  ASSERT_EQ(special.size(), 5u);
  EXPECT_TRUE(std::isnan(special[0]));
  EXPECT_EQ(special[1], std::numeric_limits<double>::infinity());
  EXPECT_EQ(special[2], -std::numeric_limits<double>::infinity());
  EXPECT_EQ(special[3], std::numeric_limits<double>::infinity());
  EXPECT_EQ(special[4], -std::numeric_limits<double>::infinity());
}

TEST(ArrayText, ReadsNullElementsOnlyWhenAskedTo) {
  const auto with_nulls = parse_array_with_nulls<std::int32_t>("{1,NULL,null,3}");
  EXPECT_EQ(with_nulls,
            (std::vector<std::optional<std::int32_t>>{1, std::nullopt, std::nullopt, 3}));
  // A quoted "NULL" is the text, not a NULL.
  EXPECT_EQ(parse_array_with_nulls<std::string>(R"({"NULL",NULL})"),
            (std::vector<std::optional<std::string>>{"NULL", std::nullopt}));
  try {
    parse_array<std::int32_t>("{1,NULL}");
    FAIL() << "a NULL element was accepted";
  } catch (const ArrayTextError& e) {
    EXPECT_STREQ(e.what(), "integer array '{1,NULL}': NULL element at position 1");
  }
}

TEST(ArrayText, RefusesMalformedTextSayingWhatIsWrong) {
  const auto message = [](auto parse, const char* text) -> std::string {
    try {
      parse(text);
    } catch (const ArrayTextError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  const auto ints = [](const char* t) { return parse_array<std::int32_t>(t); };
  const auto uints = [](const char* t) { return parse_array<std::uint32_t>(t); };
  const auto floats = [](const char* t) { return parse_array<double>(t); };
  const auto texts = [](const char* t) { return parse_array<std::string>(t); };
  EXPECT_EQ(message(ints, "1,2"), "integer array '1,2': expected {v1,v2,...}");
  EXPECT_EQ(message(ints, ""), "integer array '': expected {v1,v2,...}");
  EXPECT_EQ(message(ints, "{1,,2}"), "integer array '{1,,2}': element 1 is empty");
  EXPECT_EQ(message(ints, "{1,a}"), "integer array '{1,a}': element 1 'a' is not of type integer");
  EXPECT_EQ(message(ints, "{2147483648}"),
            "integer array '{2147483648}': element 0 '2147483648' is not of type integer");
  EXPECT_EQ(message(uints, "{-1}"),
            "unsigned 32-bit integer array '{-1}': element 0 '-1' is not of type unsigned 32-bit "
            "integer");
  EXPECT_EQ(message(ints, "{ 1}"),
            "integer array '{ 1}': element 0: unexpected ' ' (the server writes no spaces, quotes "
            "or braces in a bare element)");
  EXPECT_EQ(message(ints, "{{1},{2}}"),
            "integer array '{{1},{2}}': nested arrays (more than one dimension) are not supported");
  EXPECT_EQ(message(ints, "[0:1]={1,2}"),
            "integer array '[0:1]={1,2}': explicit bounds (a lower bound other than 1) are not "
            "supported");
  EXPECT_EQ(message(floats, "{1.5,nan(x)}"),
            "double precision array '{1.5,nan(x)}': element 1 'nan(x)' is not of type double "
            "precision");
  EXPECT_EQ(message(floats, "{1e400}"),
            "double precision array '{1e400}': element 0 '1e400' is not of type double precision");
  EXPECT_EQ(message(texts, R"({"open})"),
            R"(text array '{"open}': element 0: unterminated quoted element)");
  EXPECT_EQ(message(texts, R"({"a"b})"),
            R"(text array '{"a"b}': after element 0: expected ',' or '}', not 'b')");
  EXPECT_EQ(message(ints, "{1.5}"),
            "integer array '{1.5}': element 0 '1.5' is not of type integer");
  // Long text is cut in the message.
  const std::string long_text = "{" + std::string(100, '1') + "}";
  EXPECT_EQ(message(ints, long_text.c_str()).find("..."), 75u);
}

// What the server writes parses; what ArrayText writes the server reads as the same values.
TEST(ArrayTextServer, RoundTripsThroughPostgres) {
  testing::TestDatabase database(false);
  db::Connection conn = database.connect();

  const std::vector<std::int32_t> ints = {3, -7, std::numeric_limits<std::int32_t>::min()};
  db::Result r = conn.exec(
      "SELECT $1::int[], cardinality($1::int[]), $1::int[] = "
      "ARRAY[3, -7, -2147483648]::int[]",
      db::Params().add(format_array(ints)));
  EXPECT_EQ(parse_array<std::int32_t>(r.text(0, 0)), ints);
  EXPECT_EQ(r.text(0, 2), "t");

  const std::vector<std::int64_t> longs = {std::numeric_limits<std::int64_t>::max(), 0};
  r = conn.exec("SELECT $1::bigint[]", db::Params().add(format_array(longs)));
  EXPECT_EQ(parse_array<std::int64_t>(r.text(0, 0)), longs);

  const std::vector<double> floats = {0.1,
                                      1.0 / 3.0,
                                      -2.5e300,
                                      5e-324,
                                      std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity()};
  r = conn.exec(
      "SELECT $1::float8[], $1::float8[] = ARRAY[0.1, 1.0::float8 / 3, -2.5e300, 5e-324, "
      "'Infinity', '-Infinity']::float8[]",
      db::Params().add(format_array(floats)));
  EXPECT_EQ(parse_array<double>(r.text(0, 0)), floats) << r.text(0, 0);
  EXPECT_EQ(r.text(0, 1), "t");
  r = conn.exec("SELECT ARRAY['NaN'::float8, 1.5], ($1::float8[])[1] = 'NaN'::float8",
                db::Params().add(format_array(std::vector<double>{std::nan("")})));
  const std::vector<double> nan = parse_array<double>(r.text(0, 0));
  ASSERT_EQ(nan.size(), 2u);
  EXPECT_TRUE(std::isnan(nan[0]));
  EXPECT_EQ(nan[1], 1.5);
  EXPECT_EQ(r.text(0, 1), "t");

  // The server quotes only what needs it, and writes NULL bare; both parse.
  const std::vector<std::optional<std::string>> texts = {"plain", "a b",    "NULL",       "",
                                                         "{,}",   "q\"b\\", std::nullopt, "é"};
  r = conn.exec("SELECT $1::text[], ($1::text[])[7] IS NULL, ($1::text[])[3] = 'NULL'",
                db::Params().add(format_array(texts)));
  EXPECT_EQ(parse_array_with_nulls<std::string>(r.text(0, 0)), texts) << r.text(0, 0);
  EXPECT_EQ(r.text(0, 1), "t");
  EXPECT_EQ(r.text(0, 2), "t");

  r = conn.exec("SELECT '{}'::int[], ARRAY[1, NULL, 3]");
  EXPECT_TRUE(parse_array<std::int32_t>(r.text(0, 0)).empty());
  EXPECT_EQ(parse_array_with_nulls<std::int32_t>(r.text(0, 1)),
            (std::vector<std::optional<std::int32_t>>{1, std::nullopt, 3}));
  // A lower bound other than 1 is written with its bounds: refused, not misread.
  r = conn.exec("SELECT '[0:1]={5,6}'::int[]");
  EXPECT_THROW(parse_array<std::int32_t>(r.text(0, 0)), ArrayTextError);
}

}  // namespace
}  // namespace relay

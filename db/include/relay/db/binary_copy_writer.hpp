#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "relay/command.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/copy_stream.hpp"

namespace relay::db {

// Streams rows into `COPY table (columns) FROM STDIN (FORMAT binary)`. Binary COPY skips the
// server's text parsing of every value (integers, floats, timestamps, hex bytea, array literals),
// which is most of what a text COPY of laser scans costs the server. Each value must be exactly
// the column's type (int4 into integer, int2 into smallint, ...): the server reads the bytes
// without conversion and rejects a wrong width. Like CopyWriter, the whole COPY is one
// statement: a malformed row aborts it and none of its rows is stored.
class BinaryCopyWriter : public CopyStream {
 public:
  // `copy_sql` is the COPY statement including "(FORMAT binary)"; `columns` is how many fields
  // every row must have.
  BinaryCopyWriter(Connection& conn, const std::string& copy_sql, int columns);

  BinaryCopyWriter& int2(std::int16_t value);
  BinaryCopyWriter& int4(std::int32_t value);
  BinaryCopyWriter& int8(std::int64_t value);
  BinaryCopyWriter& float8(double value);
  BinaryCopyWriter& boolean(bool value);
  // Microseconds since 1970-01-01 UTC; stored as PostgreSQL's microseconds since 2000-01-01.
  BinaryCopyWriter& timestamptz(TimePoint value);
  // PostgreSQL's own representation: microseconds since 2000-01-01 00:00 UTC (INT64_MAX and
  // INT64_MIN are 'infinity' and '-infinity').
  BinaryCopyWriter& timestamptz_pg_us(std::int64_t us_since_2000);
  // text, varchar, name: the bytes as they are (the server checks the encoding).
  BinaryCopyWriter& text(std::string_view value);
  BinaryCopyWriter& bytea(std::span<const std::uint8_t> value);
  // integer[] and double precision[], one dimension, lower bound 1, no NULL elements; an empty
  // span is the empty array '{}'.
  BinaryCopyWriter& int4_array(std::span<const std::int32_t> values);
  BinaryCopyWriter& float8_array(std::span<const double> values);
  BinaryCopyWriter& null();
  // The value written by `put` (e.g. &BinaryCopyWriter::int4), or NULL when there is none.
  template <typename T, typename Value>
  BinaryCopyWriter& value_or_null(const std::optional<Value>& value,
                                  BinaryCopyWriter& (BinaryCopyWriter::*put)(T)) {
    return value ? (this->*put)(*value) : null();
  }
  // Ends the current row; throws DbError (and aborts the COPY) when its field count is wrong.
  void end_row() { end_row_with({}); }

  // Sends the trailer and the end of data; returns the number of rows the server stored.
  std::int64_t finish();

  // Microseconds between the Unix epoch and PostgreSQL's (2000-01-01 00:00 UTC).
  static constexpr std::int64_t kPgEpochOffsetUs = 946684800LL * 1000000LL;

 private:
  void begin_field(std::int32_t length);
  void put16(std::uint16_t v);
  void put32(std::uint32_t v);
  void put64(std::uint64_t v);
};

}  // namespace relay::db

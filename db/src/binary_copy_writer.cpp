#include "relay/db/binary_copy_writer.hpp"

#include <libpq-fe.h>

#include <bit>
#include <limits>

namespace relay::db {

namespace {

// "PGCOPY\n\377\r\n\0": the signature, built to be mangled by any newline or 8-bit conversion.
constexpr char kSignature[] = {'P', 'G', 'C', 'O', 'P', 'Y', '\n', '\377', '\r', '\n', '\0'};
constexpr std::uint32_t kInt4Oid = 23;
constexpr std::uint32_t kFloat8Oid = 701;

}  // namespace

BinaryCopyWriter::BinaryCopyWriter(Connection& conn, const std::string& copy_sql, int columns)
    : CopyStream(conn, columns) {
  if (columns < 1 || columns > std::numeric_limits<std::int16_t>::max()) {
    throw DbError("binary COPY needs 1.." +
                  std::to_string(std::numeric_limits<std::int16_t>::max()) + " columns");
  }
  const Result r = start(copy_sql, 16384);
  if (PQbinaryTuples(r.get()) != 1) {
    // The server expects text: end the COPY it started, storing nothing.
    abort("not a binary COPY");
    throw DbError("\"" + copy_sql + "\" is not a binary COPY (add (FORMAT binary))");
  }
  buffer_.append(kSignature, sizeof kSignature);
  put32(0);  // flags: no OIDs
  put32(0);  // header extension length
}

void BinaryCopyWriter::put16(std::uint16_t v) {
  const char b[2] = {static_cast<char>(v >> 8), static_cast<char>(v)};
  buffer_.append(b, 2);
}

void BinaryCopyWriter::put32(std::uint32_t v) {
  const char b[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                     static_cast<char>(v >> 8), static_cast<char>(v)};
  buffer_.append(b, 4);
}

void BinaryCopyWriter::put64(std::uint64_t v) {
  put32(static_cast<std::uint32_t>(v >> 32));
  put32(static_cast<std::uint32_t>(v));
}

void BinaryCopyWriter::begin_field(std::int32_t length) {
  if (!active_) throw DbError("COPY already finished or aborted");
  if (fields_in_row_ == 0) put16(static_cast<std::uint16_t>(columns_));
  ++fields_in_row_;
  put32(static_cast<std::uint32_t>(length));
}

BinaryCopyWriter& BinaryCopyWriter::int2(std::int16_t value) {
  begin_field(2);
  put16(static_cast<std::uint16_t>(value));
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::int4(std::int32_t value) {
  begin_field(4);
  put32(static_cast<std::uint32_t>(value));
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::int8(std::int64_t value) {
  begin_field(8);
  put64(static_cast<std::uint64_t>(value));
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::float8(double value) {
  begin_field(8);
  // IEEE 754 bits in network order: NaN and the infinities travel like any other value.
  put64(std::bit_cast<std::uint64_t>(value));
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::boolean(bool value) {
  begin_field(1);
  buffer_.push_back(value ? '\1' : '\0');
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::timestamptz(TimePoint value) {
  return timestamptz_pg_us(value.time_since_epoch().count() - kPgEpochOffsetUs);
}

BinaryCopyWriter& BinaryCopyWriter::timestamptz_pg_us(std::int64_t us_since_2000) {
  return int8(us_since_2000);
}

BinaryCopyWriter& BinaryCopyWriter::text(std::string_view value) {
  if (value.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw DbError("COPY field of " + std::to_string(value.size()) + " bytes is too long");
  }
  begin_field(static_cast<std::int32_t>(value.size()));
  buffer_.append(value.data(), value.size());
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::bytea(std::span<const std::uint8_t> value) {
  return text(std::string_view(reinterpret_cast<const char*>(value.data()), value.size()));
}

BinaryCopyWriter& BinaryCopyWriter::int4_array(std::span<const std::int32_t> values) {
  // ndim, has-null flag, element type, then (size, lower bound) per dimension; the server
  // writes an empty array with ndim 0 and no dimension, and reads it back the same way.
  const bool empty = values.empty();
  begin_field(static_cast<std::int32_t>(12 + (empty ? 0 : 8) + values.size() * 8));
  put32(empty ? 0 : 1);
  put32(0);
  put32(kInt4Oid);
  if (!empty) {
    put32(static_cast<std::uint32_t>(values.size()));
    put32(1);
  }
  for (std::int32_t v : values) {
    put32(4);
    put32(static_cast<std::uint32_t>(v));
  }
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::float8_array(std::span<const double> values) {
  const bool empty = values.empty();
  begin_field(static_cast<std::int32_t>(12 + (empty ? 0 : 8) + values.size() * 12));
  put32(empty ? 0 : 1);
  put32(0);
  put32(kFloat8Oid);
  if (!empty) {
    put32(static_cast<std::uint32_t>(values.size()));
    put32(1);
  }
  for (double v : values) {
    put32(8);
    put64(std::bit_cast<std::uint64_t>(v));
  }
  return *this;
}

BinaryCopyWriter& BinaryCopyWriter::null() {
  begin_field(-1);
  return *this;
}

std::int64_t BinaryCopyWriter::finish() {
  if (!active_) throw DbError("COPY already finished or aborted");
  if (fields_in_row_ != 0) end_row();
  // The trailer: a field count of -1.
  return finish_with(std::string_view("\xff\xff", 2));
}

}  // namespace relay::db

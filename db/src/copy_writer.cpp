#include "relay/db/copy_writer.hpp"

#include <libpq-fe.h>

#include <array>
#include <charconv>

#include "copy_in.hpp"

namespace relay::db {

namespace {
constexpr std::size_t kFlushBytes = 256 * 1024;
}

CopyWriter::CopyWriter(Connection& conn, const std::string& copy_sql, int columns)
    : conn_(conn), columns_(columns) {
  copy_in::start(conn_, copy_sql);
  buffer_.reserve(kFlushBytes + 4096);
}

CopyWriter::~CopyWriter() {
  if (active_) {
    try {
      abort("copy writer destroyed before finish()");
    } catch (const DbError&) {
      // The connection is already broken; the server drops the unfinished COPY with it.
    }
  }
}

void CopyWriter::separator() {
  if (fields_in_row_ > 0) buffer_.push_back('\t');
  ++fields_in_row_;
}

void append_copy_text(std::string& out, std::string_view text) {
  for (char c : text) {
    switch (c) {
      case '\\':
        out += "\\\\";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        out.push_back(c);
    }
  }
}

CopyWriter& CopyWriter::field(std::string_view text) {
  separator();
  append_copy_text(buffer_, text);
  return *this;
}

CopyWriter& CopyWriter::field(std::int64_t value) {
  separator();
  std::array<char, 24> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  buffer_.append(buf.data(), end);
  return *this;
}

CopyWriter& CopyWriter::field(double value) {
  separator();
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  buffer_.append(buf.data(), end);
  return *this;
}

CopyWriter& CopyWriter::null() {
  separator();
  buffer_ += "\\N";
  return *this;
}

void CopyWriter::end_row() {
  if (fields_in_row_ != columns_) {
    const std::string what = "COPY row " + std::to_string(rows_ + 1) + " has " +
                             std::to_string(fields_in_row_) + " fields, expected " +
                             std::to_string(columns_);
    abort(what);
    throw DbError(what + "; nothing of this COPY was stored");
  }
  buffer_.push_back('\n');
  fields_in_row_ = 0;
  ++rows_;
  if (buffer_.size() >= kFlushBytes) flush(false);
}

void CopyWriter::flush(bool force) {
  if (buffer_.empty() && !force) return;
  try {
    copy_in::send(conn_, buffer_);
  } catch (const ConnectionError&) {
    active_ = false;
    throw;
  }
  buffer_.clear();
}

std::int64_t CopyWriter::finish() {
  if (!active_) throw DbError("COPY already finished or aborted");
  if (fields_in_row_ != 0) end_row();
  flush(false);
  active_ = false;
  return copy_in::end(conn_);
}

void CopyWriter::abort(const std::string& reason) {
  if (!active_) return;
  active_ = false;
  buffer_.clear();
  copy_in::abort(conn_, reason);
}

}  // namespace relay::db

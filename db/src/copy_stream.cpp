#include "relay/db/copy_stream.hpp"

#include "copy_in.hpp"

namespace relay::db {

namespace {
// Large enough that a 1081-row scan batch goes in a few sends, small enough to bound memory.
constexpr std::size_t kFlushBytes = 256 * 1024;
}  // namespace

CopyStream::CopyStream(Connection& conn, int columns) : conn_(conn), columns_(columns) {}

CopyStream::~CopyStream() {
  if (active_) {
    try {
      abort("copy writer destroyed before finish()");
    } catch (const DbError&) {
      // The connection is already broken; the server drops the unfinished COPY with it.
    }
  }
}

Result CopyStream::start(const std::string& copy_sql, std::size_t reserve_bytes) {
  Result r = copy_in::start(conn_, copy_sql);
  active_ = true;
  buffer_.reserve(kFlushBytes + reserve_bytes);
  return r;
}

void CopyStream::end_row_with(std::string_view row_end) {
  if (fields_in_row_ != columns_) {
    const std::string what = "COPY row " + std::to_string(rows_ + 1) + " has " +
                             std::to_string(fields_in_row_) + " fields, expected " +
                             std::to_string(columns_);
    abort(what);
    throw DbError(what + "; nothing of this COPY was stored");
  }
  buffer_.append(row_end);
  fields_in_row_ = 0;
  ++rows_;
  if (buffer_.size() >= kFlushBytes) flush();
}

void CopyStream::flush() {
  if (buffer_.empty()) return;
  try {
    copy_in::send(conn_, buffer_);
  } catch (const ConnectionError&) {
    active_ = false;
    throw;
  }
  buffer_.clear();
}

std::int64_t CopyStream::finish_with(std::string_view trailer) {
  buffer_.append(trailer);
  flush();
  active_ = false;
  return copy_in::end(conn_);
}

void CopyStream::abort(const std::string& reason) {
  if (!active_) return;
  active_ = false;
  buffer_.clear();
  copy_in::abort(conn_, reason);
}

}  // namespace relay::db

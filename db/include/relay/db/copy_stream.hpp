#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "relay/db/connection.hpp"

namespace relay::db {

// What the text and the binary COPY writer share: one COPY FROM STDIN statement fed from a
// buffer sent in large chunks, a field count checked at every row's end, and the end or abort
// of the statement. Not used on its own: CopyWriter and BinaryCopyWriter encode the fields.
// Nothing here is virtual, so the per-field path stays inline in the writers.
class CopyStream {
 public:
  CopyStream(const CopyStream&) = delete;
  CopyStream& operator=(const CopyStream&) = delete;

  // Abandons the COPY; the server stores none of its rows.
  void abort(const std::string& reason);

  std::int64_t rows_written() const { return rows_; }

 protected:
  // `columns` is how many fields every row must have.
  CopyStream(Connection& conn, int columns);
  // Aborts a COPY that was started and neither finished nor aborted.
  ~CopyStream();

  // Runs the COPY statement; from here on the stream is active. Returns the server's answer.
  Result start(const std::string& copy_sql, std::size_t reserve_bytes);
  // Ends the current row with `row_end` (the format's row terminator, maybe none); throws
  // DbError (and aborts the COPY) when its field count is wrong.
  void end_row_with(std::string_view row_end);
  // Sends what is buffered plus `trailer` and the end of data; returns the rows stored.
  std::int64_t finish_with(std::string_view trailer);

  Connection& conn_;
  int columns_;
  int fields_in_row_ = 0;
  std::int64_t rows_ = 0;
  std::string buffer_;
  bool active_ = false;

 private:
  void flush();
};

}  // namespace relay::db

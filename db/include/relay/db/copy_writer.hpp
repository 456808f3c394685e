#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "relay/db/connection.hpp"
#include "relay/db/copy_stream.hpp"

namespace relay::db {

// Appends `text` as one field of COPY's text format: backslash, tab, newline and carriage return
// escaped. For writers of COPY data elsewhere (a file psql's \copy reads) to send exactly what
// CopyWriter sends.
void append_copy_text(std::string& out, std::string_view text);

// Streams rows into `COPY table (columns) FROM STDIN` in text format. The whole COPY is one
// statement: when a row is malformed (wrong field count, or the server rejects a value) the
// COPY is aborted and no row of it is stored.
class CopyWriter : public CopyStream {
 public:
  // `copy_sql` is the COPY statement, e.g. "COPY laser_points (robot_id, step) FROM STDIN";
  // `columns` is how many fields every row must have.
  CopyWriter(Connection& conn, const std::string& copy_sql, int columns);

  CopyWriter& field(std::string_view text);
  CopyWriter& field(std::int64_t value);
  CopyWriter& field(std::int32_t value) { return field(static_cast<std::int64_t>(value)); }
  CopyWriter& field(double value);
  CopyWriter& null();
  // The value, or NULL when there is none.
  template <typename T>
  CopyWriter& field(const std::optional<T>& value) {
    return value ? field(*value) : null();
  }
  // Ends the current row; throws DbError (and aborts the COPY) when its field count is wrong.
  void end_row() { end_row_with("\n"); }

  // Sends the end of data and returns the number of rows the server stored.
  std::int64_t finish();

 private:
  void separator();
};

}  // namespace relay::db

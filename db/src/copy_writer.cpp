#include "relay/db/copy_writer.hpp"

#include "append_number.hpp"

namespace relay::db {

CopyWriter::CopyWriter(Connection& conn, const std::string& copy_sql, int columns)
    : CopyStream(conn, columns) {
  start(copy_sql, 4096);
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
  append_number(buffer_, value);
  return *this;
}

CopyWriter& CopyWriter::field(double value) {
  separator();
  append_number(buffer_, value);
  return *this;
}

CopyWriter& CopyWriter::null() {
  separator();
  buffer_ += "\\N";
  return *this;
}

std::int64_t CopyWriter::finish() {
  if (!active_) throw DbError("COPY already finished or aborted");
  if (fields_in_row_ != 0) end_row();
  return finish_with({});
}

}  // namespace relay::db

#include "copy_in.hpp"

#include <libpq-fe.h>

namespace relay::db::copy_in {

Result start(Connection& conn, const std::string& copy_sql) {
  Result r = conn.exec(copy_sql);
  if (PQresultStatus(r.get()) != PGRES_COPY_IN) {
    throw DbError("\"" + copy_sql + "\" did not start COPY FROM STDIN");
  }
  return r;
}

void send(Connection& conn, std::string_view data) {
  if (PQputCopyData(conn.native(), data.data(), static_cast<int>(data.size())) != 1) {
    throw ConnectionError("sending COPY data: " + one_line(PQerrorMessage(conn.native())));
  }
}

std::int64_t end(Connection& conn) {
  if (PQputCopyEnd(conn.native(), nullptr) != 1) {
    throw ConnectionError("ending COPY: " + one_line(PQerrorMessage(conn.native())));
  }
  Result result(PQgetResult(conn.native()));
  // Drain so the connection is ready for the next command.
  while (pg_result* extra = PQgetResult(conn.native())) PQclear(extra);
  if (PQresultStatus(result.get()) != PGRES_COMMAND_OK) {
    throw_result_error(result.get(), "COPY failed", conn.ok());
  }
  return result.affected_rows();
}

void abort(Connection& conn, const std::string& reason) {
  PQputCopyEnd(conn.native(), reason.c_str());
  while (pg_result* r = PQgetResult(conn.native())) PQclear(r);
}

}  // namespace relay::db::copy_in

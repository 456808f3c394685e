#include "relay/db/pipeline.hpp"

#include <libpq-fe.h>
#include <poll.h>

#include <optional>

namespace relay::db {

Pipeline::Pipeline(Connection& conn) : conn_(conn) {
  // Non-blocking sends let us read replies while the send buffer is full, so a long pipeline
  // cannot deadlock against a server that is blocked writing its results.
  if (PQsetnonblocking(conn_.native(), 1) != 0 || PQenterPipelineMode(conn_.native()) != 1) {
    throw DbError("cannot enter pipeline mode: " + one_line(PQerrorMessage(conn_.native())));
  }
}

Pipeline::~Pipeline() {
  if (pending_ > 0) {
    try {
      sync();
    } catch (const DbError&) {
      // The caller abandoned the pipeline (normally while unwinding another error).
    }
  }
  PQexitPipelineMode(conn_.native());
  PQsetnonblocking(conn_.native(), 0);
}

void Pipeline::flush() {
  pg_conn* c = conn_.native();
  for (;;) {
    const int r = PQflush(c);
    if (r == 0) return;
    if (r < 0) throw ConnectionError("pipeline send: " + one_line(PQerrorMessage(c)));
    pollfd fd{PQsocket(c), POLLIN | POLLOUT, 0};
    ::poll(&fd, 1, 1000);
    if ((fd.revents & POLLIN) != 0 && PQconsumeInput(c) == 0) {
      throw ConnectionError("pipeline receive: " + one_line(PQerrorMessage(c)));
    }
  }
}

void Pipeline::send(std::string_view sql, const Params& params) {
  if (PQsendQueryParams(conn_.native(), std::string(sql).c_str(), params.size(), nullptr,
                        params.values(), nullptr, nullptr, 0) != 1) {
    throw ConnectionError("pipeline send: " + one_line(PQerrorMessage(conn_.native())));
  }
  ++pending_;
  flush();
}

void Pipeline::send_prepared(const std::string& name, const Params& params) {
  if (PQsendQueryPrepared(conn_.native(), name.c_str(), params.size(), params.values(), nullptr,
                          nullptr, 0) != 1) {
    throw ConnectionError("pipeline send " + name + ": " +
                          one_line(PQerrorMessage(conn_.native())));
  }
  ++pending_;
  flush();
}

std::int64_t Pipeline::sync() {
  std::int64_t affected = 0;
  std::optional<DbError> error = drain(affected);
  // A failed explicit transaction stays open and aborted after the sync point; end it here so the
  // batch fails as a unit and the connection is ready for the next one.
  if (error && PQtransactionStatus(conn_.native()) == PQTRANS_INERROR) {
    send("ROLLBACK");
    std::int64_t ignored = 0;
    drain(ignored);
  }
  if (error) throw *error;
  return affected;
}

std::optional<DbError> Pipeline::drain(std::int64_t& affected) {
  pg_conn* c = conn_.native();
  if (PQpipelineSync(c) != 1) {
    throw ConnectionError("pipeline sync: " + one_line(PQerrorMessage(c)));
  }
  flush();
  std::optional<DbError> first_error;
  // Each queued statement yields its result then NULL; the sync point yields PIPELINE_SYNC.
  for (;;) {
    PGresult* r = PQgetResult(c);
    if (r == nullptr) {
      if (PQstatus(c) != CONNECTION_OK) {
        pending_ = 0;
        throw ConnectionError("pipeline: connection lost: " + one_line(PQerrorMessage(c)));
      }
      continue;
    }
    Result result(r);
    const ExecStatusType status = PQresultStatus(r);
    if (status == PGRES_PIPELINE_SYNC) break;
    if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) {
      affected += result.affected_rows();
    } else if (status != PGRES_PIPELINE_ABORTED && !first_error) {
      try {
        throw_result_error(r, "pipeline statement failed", conn_.ok());
      } catch (const DbError& e) {
        first_error.emplace(e);
      }
    }
  }
  pending_ = 0;
  return first_error;
}

}  // namespace relay::db

#include "relay/db/transaction.hpp"

#include <spdlog/spdlog.h>

namespace relay::db {

Transaction::Transaction(Connection& conn, std::string_view begin_sql) : conn_(conn) {
  conn_.exec(begin_sql);
}

Transaction::~Transaction() {
  if (!open_) return;
  try {
    if (conn_.ok()) conn_.exec("ROLLBACK");
  } catch (const DbError& e) {
    // The server discards an open transaction when the session ends, so nothing is kept; say so.
    spdlog::warn("rollback failed ({}); the server aborts the transaction with the session",
                 e.what());
  }
}

void Transaction::commit() {
  open_ = false;
  conn_.exec("COMMIT");
}

void Transaction::rollback() {
  open_ = false;
  conn_.exec("ROLLBACK");
}

}  // namespace relay::db

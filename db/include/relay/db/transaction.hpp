#pragma once

#include <string_view>

#include "relay/db/connection.hpp"

namespace relay::db {

// BEGIN on construction, ROLLBACK on destruction unless commit() ran: an exception anywhere in
// the unit of work leaves nothing half-written.
class Transaction {
 public:
  explicit Transaction(Connection& conn, std::string_view begin_sql = "BEGIN");
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  void commit();
  void rollback();
  Connection& connection() { return conn_; }

 private:
  Connection& conn_;
  bool open_ = true;
};

}  // namespace relay::db

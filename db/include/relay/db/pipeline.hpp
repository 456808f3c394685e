#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "relay/db/connection.hpp"

namespace relay::db {

// libpq pipeline mode: many statements sent without waiting for each reply, one round trip at
// sync(). Statements queued between two syncs succeed or fail as a unit when wrapped in
// BEGIN/COMMIT (see send_begin/send_commit); the first error is reported and aborts the rest.
class Pipeline {
 public:
  explicit Pipeline(Connection& conn);
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;
  ~Pipeline();

  void send(std::string_view sql, const Params& params = {});
  // `name` must have been registered with Connection::prepare.
  void send_prepared(const std::string& name, const Params& params);

  // Sends a sync point and reads every pending result. Returns the rows affected by all
  // statements; throws the first error (later statements were skipped by the server).
  std::int64_t sync();

 private:
  void flush();
  // Sends a sync point and reads up to it; returns the first statement error, if any.
  std::optional<DbError> drain(std::int64_t& affected);

  Connection& conn_;
  int pending_ = 0;
};

}  // namespace relay::db

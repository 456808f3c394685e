#pragma once

#include <stdexcept>
#include <string>

struct pg_result;

namespace relay::db {

// A failure reported by the server or by libpq. `sqlstate()` is the five-character SQLSTATE when
// the server sent one (e.g. "23505" unique violation, "42501" insufficient privilege), else empty.
class DbError : public std::runtime_error {
 public:
  DbError(const std::string& what, std::string sqlstate = {})
      : std::runtime_error(what), sqlstate_(std::move(sqlstate)) {}
  const std::string& sqlstate() const noexcept { return sqlstate_; }

 private:
  std::string sqlstate_;
};

// The server could not be reached or the connection was lost.
class ConnectionError : public DbError {
 public:
  using DbError::DbError;
};

// A wait for the server ended early because the caller asked it to (Connection's interrupt
// descriptor became readable): nothing is wrong with the server, the caller is going away.
class Interrupted : public ConnectionError {
 public:
  using ConnectionError::ConnectionError;
};

// Builds a DbError from a failed result: "context: message (SQLSTATE xxxxx)". Connection-loss
// SQLSTATEs (class 08, 57P01..57P03) and results without one on a broken connection become
// ConnectionError so callers can tell "retry after reconnect" from "the statement is wrong".
[[noreturn]] void throw_result_error(const pg_result* result, const std::string& context,
                                     bool connection_ok);

// libpq messages end with a newline and may span lines; logs want one line.
std::string one_line(std::string message);

}  // namespace relay::db

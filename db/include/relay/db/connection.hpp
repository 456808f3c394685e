#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "relay/db/error.hpp"
#include "relay/db/params.hpp"
#include "relay/db/result.hpp"

struct pg_conn;

namespace relay::db {

struct Notification {
  std::string channel;
  std::string payload;
  int backend_pid = 0;
};

// Delays between reconnection attempts: initial, doubled each time, capped.
struct BackoffPolicy {
  std::chrono::milliseconds initial{100};
  std::chrono::milliseconds max{5000};
  double multiplier = 2.0;
  int max_attempts = 20;  // 0 means try forever
};

// One libpq connection, owned. Errors carry context and SQLSTATE; messages never contain the
// password (the DSN is shown redacted).
class Connection {
 public:
  explicit Connection(const std::string& dsn);
  Connection(Connection&& other) noexcept;
  Connection& operator=(Connection&& other) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  // Runs SQL with no parameters (may hold several statements; the last result is returned).
  Result exec(std::string_view sql);
  Result exec(std::string_view sql, const Params& params);

  // Registers a prepared statement. It is prepared on the server now and again, lazily, after
  // a reconnect, so callers never track server-side session state.
  void prepare(const std::string& name, const std::string& sql);
  Result exec_prepared(const std::string& name, const Params& params);
  // Makes sure `name` exists on the current server session (used by pipelines, which cannot
  // prepare synchronously mid-stream).
  void ensure_prepared(const std::string& name);

  void listen(const std::string& channel);
  // Reads whatever the server has sent without blocking and returns the next queued notification.
  std::optional<Notification> next_notification();

  bool ok() const;
  int socket() const;
  std::string user() const;
  // The server's host, or the Unix socket directory when connected through one.
  std::string host() const;
  int server_version() const;
  const std::string& redacted_dsn() const { return redacted_dsn_; }

  // Re-establishes a broken connection with backoff; re-LISTENs. Throws ConnectionError after
  // the policy's attempts. `on_retry` sees each failed attempt (for logging).
  void reconnect(const BackoffPolicy& policy = {},
                 const std::function<void(int attempt, const std::string& error)>& on_retry = {});

  pg_conn* native() const noexcept { return conn_; }

 private:
  Result check(pg_result* result, std::string_view context);
  void close() noexcept;

  pg_conn* conn_ = nullptr;
  std::string dsn_;
  std::string redacted_dsn_;
  std::map<std::string, std::string> statements_;  // name -> SQL
  std::set<std::string> prepared_on_server_;
  std::set<std::string> channels_;
};

// Opens a connection, retrying with backoff while the server is unreachable.
Connection connect_with_retry(const std::string& dsn, const BackoffPolicy& policy,
                              const std::function<void(int, const std::string&)>& on_retry = {});

}  // namespace relay::db

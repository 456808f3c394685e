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
#include "relay/db/session_options.hpp"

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
  // A daemon's session: `session`'s timeouts, keepalives and statement_timeout. With
  // `interrupt_fd` >= 0 nothing on this connection blocks in libpq: the connect and every wait
  // for a reply poll the socket and that descriptor, end with Interrupted as soon as it is
  // readable, and end with ConnectionError (the connection closed) past connect_timeout or,
  // for replies, past set_reply_limit(). The descriptor stays the caller's.
  Connection(const std::string& dsn, const SessionOptions& session, int interrupt_fd = -1);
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

  // Longest wait for a reply on an interruptible connection (0, the default: no limit beyond
  // the session's tcp_user_timeout). Sized above the statement_timeout, it catches a link that
  // drops replies silently sooner than the kernel would.
  void set_reply_limit(std::chrono::milliseconds limit) { reply_limit_ = limit; }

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

  // The TLS protocol and cipher of this session ("" when not encrypted).
  std::string tls_protocol() const;
  std::string tls_cipher() const;

  // Re-establishes a broken connection with backoff; re-LISTENs. Throws ConnectionError after
  // the policy's attempts. `on_retry` sees each failed attempt (for logging).
  void reconnect(const BackoffPolicy& policy = {},
                 const std::function<void(int attempt, const std::string& error)>& on_retry = {});

  pg_conn* native() const noexcept { return conn_; }

 private:
  Result check(pg_result* result, std::string_view context);
  // After a PQsend* call: the results of that query, read without blocking (interruptible).
  Result await_reply(int sent, std::string_view context);
  bool interruptible() const { return interrupt_fd_ >= 0; }
  void apply_session();
  void close() noexcept;

  pg_conn* conn_ = nullptr;
  std::string dsn_;
  std::string redacted_dsn_;
  std::map<std::string, std::string> statements_;  // name -> SQL
  std::set<std::string> prepared_on_server_;
  std::set<std::string> channels_;
  std::optional<SessionOptions> session_;
  int interrupt_fd_ = -1;
  std::chrono::milliseconds reply_limit_{0};
};

// Opens a connection, retrying with backoff while the server is unreachable.
// With `session`, each attempt opens a daemon's session (blocking, bounded by its timeouts).
Connection connect_with_retry(const std::string& dsn, const BackoffPolicy& policy,
                              const std::function<void(int, const std::string&)>& on_retry = {},
                              const std::optional<SessionOptions>& session = std::nullopt);

}  // namespace relay::db

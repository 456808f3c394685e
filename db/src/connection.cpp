#include "relay/db/connection.hpp"

#include <libpq-fe.h>

#include <cmath>
#include <thread>

#include "relay/db/dsn.hpp"

namespace relay::db {

namespace {

// Server notices (e.g. "relation already exists, skipping") would otherwise go to stderr and
// interleave with a tool's own output.
void ignore_notice(void*, const PGresult*) {}

pg_conn* open(const std::string& dsn, const std::string& redacted) {
  pg_conn* conn = PQconnectdb(dsn.c_str());
  if (conn == nullptr) throw ConnectionError("cannot connect to " + redacted + ": out of memory");
  if (PQstatus(conn) != CONNECTION_OK) {
    std::string message = one_line(PQerrorMessage(conn));
    PQfinish(conn);
    throw ConnectionError("cannot connect to " + redacted + ": " + message);
  }
  PQsetNoticeReceiver(conn, ignore_notice, nullptr);
  return conn;
}

}  // namespace

Connection::Connection(const std::string& dsn) : dsn_(dsn), redacted_dsn_(redact_dsn(dsn)) {
  conn_ = open(dsn_, redacted_dsn_);
}

Connection::Connection(Connection&& other) noexcept
    : conn_(other.conn_),
      dsn_(std::move(other.dsn_)),
      redacted_dsn_(std::move(other.redacted_dsn_)),
      statements_(std::move(other.statements_)),
      prepared_on_server_(std::move(other.prepared_on_server_)),
      channels_(std::move(other.channels_)) {
  other.conn_ = nullptr;
}

Connection& Connection::operator=(Connection&& other) noexcept {
  if (this != &other) {
    close();
    conn_ = other.conn_;
    other.conn_ = nullptr;
    dsn_ = std::move(other.dsn_);
    redacted_dsn_ = std::move(other.redacted_dsn_);
    statements_ = std::move(other.statements_);
    prepared_on_server_ = std::move(other.prepared_on_server_);
    channels_ = std::move(other.channels_);
  }
  return *this;
}

Connection::~Connection() {
  close();
}

void Connection::close() noexcept {
  if (conn_ != nullptr) PQfinish(conn_);
  conn_ = nullptr;
}

bool Connection::ok() const {
  return conn_ != nullptr && PQstatus(conn_) == CONNECTION_OK;
}
int Connection::socket() const {
  return conn_ ? PQsocket(conn_) : -1;
}
std::string Connection::user() const {
  return conn_ ? PQuser(conn_) : "";
}
std::string Connection::host() const {
  return conn_ ? PQhost(conn_) : "";
}
int Connection::server_version() const {
  return conn_ ? PQserverVersion(conn_) : 0;
}

Result Connection::check(pg_result* raw, std::string_view context) {
  Result result(raw);
  const ExecStatusType status = raw ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK || status == PGRES_COPY_IN ||
      status == PGRES_COPY_OUT || status == PGRES_EMPTY_QUERY) {
    return result;
  }
  if (raw == nullptr) {
    throw ConnectionError(std::string(context) + ": " + one_line(PQerrorMessage(conn_)));
  }
  throw_result_error(raw, std::string(context), ok());
}

Result Connection::exec(std::string_view sql) {
  if (conn_ == nullptr) throw ConnectionError("not connected to " + redacted_dsn_);
  return check(PQexec(conn_, std::string(sql).c_str()), "query failed");
}

Result Connection::exec(std::string_view sql, const Params& params) {
  if (conn_ == nullptr) throw ConnectionError("not connected to " + redacted_dsn_);
  return check(PQexecParams(conn_, std::string(sql).c_str(), params.size(), nullptr,
                            params.values(), nullptr, nullptr, 0),
               "query failed");
}

void Connection::prepare(const std::string& name, const std::string& sql) {
  statements_[name] = sql;
  prepared_on_server_.erase(name);
  ensure_prepared(name);
}

void Connection::ensure_prepared(const std::string& name) {
  if (prepared_on_server_.count(name) != 0) return;
  const auto it = statements_.find(name);
  if (it == statements_.end()) throw DbError("no statement named \"" + name + "\" was prepared");
  if (conn_ == nullptr) throw ConnectionError("not connected to " + redacted_dsn_);
  check(PQprepare(conn_, name.c_str(), it->second.c_str(), 0, nullptr),
        "preparing statement " + name);
  prepared_on_server_.insert(name);
}

Result Connection::exec_prepared(const std::string& name, const Params& params) {
  ensure_prepared(name);
  return check(
      PQexecPrepared(conn_, name.c_str(), params.size(), params.values(), nullptr, nullptr, 0),
      "statement " + name + " failed");
}

void Connection::listen(const std::string& channel) {
  char* quoted = PQescapeIdentifier(conn_, channel.c_str(), channel.size());
  if (quoted == nullptr) throw DbError("bad channel name: " + one_line(PQerrorMessage(conn_)));
  const std::string sql = std::string("LISTEN ") + quoted;
  PQfreemem(quoted);
  exec(sql);
  channels_.insert(channel);
}

std::optional<Notification> Connection::next_notification() {
  if (conn_ == nullptr) throw ConnectionError("not connected to " + redacted_dsn_);
  if (PQconsumeInput(conn_) == 0) {
    throw ConnectionError("reading notifications: " + one_line(PQerrorMessage(conn_)));
  }
  PGnotify* n = PQnotifies(conn_);
  if (n == nullptr) return std::nullopt;
  Notification out{n->relname, n->extra ? n->extra : "", n->be_pid};
  PQfreemem(n);
  return out;
}

void Connection::reconnect(const BackoffPolicy& policy,
                           const std::function<void(int, const std::string&)>& on_retry) {
  Connection fresh = connect_with_retry(dsn_, policy, on_retry);
  close();
  conn_ = fresh.conn_;
  fresh.conn_ = nullptr;
  prepared_on_server_.clear();
  for (const std::string& channel : std::set<std::string>(channels_)) listen(channel);
}

Connection connect_with_retry(const std::string& dsn, const BackoffPolicy& policy,
                              const std::function<void(int, const std::string&)>& on_retry) {
  std::chrono::duration<double, std::milli> delay = policy.initial;
  for (int attempt = 1;; ++attempt) {
    try {
      return Connection(dsn);
    } catch (const ConnectionError& e) {
      if (policy.max_attempts > 0 && attempt >= policy.max_attempts) throw;
      if (on_retry) on_retry(attempt, e.what());
    }
    std::this_thread::sleep_for(delay);
    delay =
        std::min<std::chrono::duration<double, std::milli>>(delay * policy.multiplier, policy.max);
  }
}

}  // namespace relay::db

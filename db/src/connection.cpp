#include "relay/db/connection.hpp"

#include <libpq-fe.h>
#include <poll.h>

#include <cerrno>
#include <cmath>
#include <thread>
#include <vector>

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

using SteadyClock = std::chrono::steady_clock;

enum class Wait { kReady, kInterrupted, kTimedOut };

// Until `sock` is ready for `events`, `interrupt_fd` is readable, or `deadline` (none: max()).
Wait wait_for(int sock, short events, int interrupt_fd, SteadyClock::time_point deadline) {
  while (true) {
    int timeout_ms = -1;
    if (deadline != SteadyClock::time_point::max()) {
      const auto left = deadline - SteadyClock::now();
      if (left <= SteadyClock::duration::zero()) return Wait::kTimedOut;
      timeout_ms = static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(left).count());
    }
    pollfd fds[2] = {{sock, events, 0}, {interrupt_fd, POLLIN, 0}};
    const int n = ::poll(fds, interrupt_fd >= 0 ? 2 : 1, timeout_ms);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Wait::kReady;  // let libpq report what is wrong with the socket
    }
    if (interrupt_fd >= 0 && (fds[1].revents & POLLIN) != 0) return Wait::kInterrupted;
    if (n > 0 && fds[0].revents != 0) return Wait::kReady;
  }
}

struct Keywords {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<const char*> keys;
  std::vector<const char*> values;

  Keywords(const std::string& dsn, const SessionOptions& session)
      : pairs(session_keywords(session, dsn)) {
    // The DSN goes in as dbname with expand_dbname set: libpq reads it as a whole connection
    // string; session_keywords() left out everything it sets, so the order does not matter.
    keys.push_back("dbname");
    values.push_back(dsn.c_str());
    for (const auto& [k, v] : pairs) {
      keys.push_back(k.c_str());
      values.push_back(v.c_str());
    }
    keys.push_back(nullptr);
    values.push_back(nullptr);
  }
};

[[noreturn]] void fail_connect(pg_conn* conn, const std::string& redacted) {
  std::string message = one_line(PQerrorMessage(conn));
  PQfinish(conn);
  throw ConnectionError("cannot connect to " + redacted + ": " + message);
}

pg_conn* open_session(const std::string& dsn, const std::string& redacted,
                      const SessionOptions& session, int interrupt_fd) {
  const Keywords kw(dsn, session);
  if (interrupt_fd < 0) {
    pg_conn* conn = PQconnectdbParams(kw.keys.data(), kw.values.data(), 1);
    if (conn == nullptr) throw ConnectionError("cannot connect to " + redacted + ": out of memory");
    if (PQstatus(conn) != CONNECTION_OK) fail_connect(conn, redacted);
    PQsetNoticeReceiver(conn, ignore_notice, nullptr);
    return conn;
  }
  pg_conn* conn = PQconnectStartParams(kw.keys.data(), kw.values.data(), 1);
  if (conn == nullptr) throw ConnectionError("cannot connect to " + redacted + ": out of memory");
  if (PQstatus(conn) == CONNECTION_BAD) fail_connect(conn, redacted);
  // libpq enforces connect_timeout only in its blocking calls: here it is ours to enforce.
  const auto deadline = SteadyClock::now() + session.connect_timeout;
  PostgresPollingStatusType state = PGRES_POLLING_WRITING;
  while (state != PGRES_POLLING_OK) {
    if (state == PGRES_POLLING_FAILED) fail_connect(conn, redacted);
    const short events = state == PGRES_POLLING_READING ? POLLIN : POLLOUT;
    switch (wait_for(PQsocket(conn), events, interrupt_fd, deadline)) {
      case Wait::kInterrupted:
        PQfinish(conn);
        throw Interrupted("connecting to " + redacted + ": interrupted");
      case Wait::kTimedOut:
        PQfinish(conn);
        throw ConnectionError("cannot connect to " + redacted + ": no answer within " +
                              std::to_string(session.connect_timeout.count()) + " s");
      case Wait::kReady:
        break;
    }
    state = PQconnectPoll(conn);
  }
  PQsetNoticeReceiver(conn, ignore_notice, nullptr);
  return conn;
}

}  // namespace

Connection::Connection(const std::string& dsn) : dsn_(dsn), redacted_dsn_(redact_dsn(dsn)) {
  conn_ = open(dsn_, redacted_dsn_);
}

Connection::Connection(const std::string& dsn, const SessionOptions& session, int interrupt_fd)
    : dsn_(dsn), redacted_dsn_(redact_dsn(dsn)), session_(session), interrupt_fd_(interrupt_fd) {
  conn_ = open_session(dsn_, redacted_dsn_, session, interrupt_fd);
  try {
    apply_session();
  } catch (...) {
    close();
    throw;
  }
}

void Connection::apply_session() {
  if (!session_ || session_->statement_timeout.count() == 0) return;
  exec("SELECT set_config('statement_timeout', $1, false)",
       Params().add(std::to_string(session_->statement_timeout.count())));
}

Connection::Connection(Connection&& other) noexcept
    : conn_(other.conn_),
      dsn_(std::move(other.dsn_)),
      redacted_dsn_(std::move(other.redacted_dsn_)),
      statements_(std::move(other.statements_)),
      prepared_on_server_(std::move(other.prepared_on_server_)),
      channels_(std::move(other.channels_)),
      session_(std::move(other.session_)),
      interrupt_fd_(other.interrupt_fd_),
      reply_limit_(other.reply_limit_) {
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
    session_ = std::move(other.session_);
    interrupt_fd_ = other.interrupt_fd_;
    reply_limit_ = other.reply_limit_;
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

std::string Connection::tls_protocol() const {
  const char* v = conn_ && PQsslInUse(conn_) ? PQsslAttribute(conn_, "protocol") : nullptr;
  return v ? v : "";
}

std::string Connection::tls_cipher() const {
  const char* v = conn_ && PQsslInUse(conn_) ? PQsslAttribute(conn_, "cipher") : nullptr;
  return v ? v : "";
}

Result Connection::await_reply(int sent, std::string_view context) {
  if (sent == 0) {
    const std::string message = one_line(PQerrorMessage(conn_));
    throw ConnectionError(std::string(context) + ": " + message);
  }
  const auto deadline =
      reply_limit_.count() > 0 ? SteadyClock::now() + reply_limit_ : SteadyClock::time_point::max();
  pg_result* first_error = nullptr;
  pg_result* last = nullptr;
  auto clear_all = [&] {
    if (first_error != nullptr) PQclear(first_error);
    if (last != nullptr) PQclear(last);
  };
  while (true) {
    while (PQisBusy(conn_) != 0) {
      const Wait w = wait_for(PQsocket(conn_), POLLIN, interrupt_fd_, deadline);
      if (w == Wait::kInterrupted) {
        clear_all();
        close();
        throw Interrupted(std::string(context) + ": interrupted");
      }
      if (w == Wait::kTimedOut) {
        clear_all();
        close();
        throw ConnectionError(std::string(context) + ": no reply within " +
                              std::to_string(reply_limit_.count()) + " ms");
      }
      if (PQconsumeInput(conn_) == 0) {
        clear_all();
        throw ConnectionError(std::string(context) + ": " + one_line(PQerrorMessage(conn_)));
      }
    }
    pg_result* r = PQgetResult(conn_);
    if (r == nullptr) break;
    const ExecStatusType status = PQresultStatus(r);
    if (status == PGRES_COPY_IN || status == PGRES_COPY_OUT || status == PGRES_COPY_BOTH) {
      clear_all();
      return check(r, context);  // the caller streams the data; no more results until then
    }
    if ((status == PGRES_FATAL_ERROR || status == PGRES_BAD_RESPONSE) && first_error == nullptr) {
      first_error = r;
      continue;
    }
    if (last != nullptr) PQclear(last);
    last = r;
  }
  if (first_error != nullptr) {
    if (last != nullptr) PQclear(last);
    return check(first_error, context);
  }
  return check(last, context);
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
  if (interruptible())
    return await_reply(PQsendQuery(conn_, std::string(sql).c_str()), "query failed");
  return check(PQexec(conn_, std::string(sql).c_str()), "query failed");
}

Result Connection::exec(std::string_view sql, const Params& params) {
  if (conn_ == nullptr) throw ConnectionError("not connected to " + redacted_dsn_);
  if (interruptible()) {
    return await_reply(PQsendQueryParams(conn_, std::string(sql).c_str(), params.size(), nullptr,
                                         params.values(), nullptr, nullptr, 0),
                       "query failed");
  }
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
  if (interruptible()) {
    await_reply(PQsendPrepare(conn_, name.c_str(), it->second.c_str(), 0, nullptr),
                "preparing statement " + name);
  } else {
    check(PQprepare(conn_, name.c_str(), it->second.c_str(), 0, nullptr),
          "preparing statement " + name);
  }
  prepared_on_server_.insert(name);
}

Result Connection::exec_prepared(const std::string& name, const Params& params) {
  ensure_prepared(name);
  if (interruptible()) {
    return await_reply(PQsendQueryPrepared(conn_, name.c_str(), params.size(), params.values(),
                                           nullptr, nullptr, 0),
                       "statement " + name + " failed");
  }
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
  if (interruptible()) {
    throw std::logic_error("reconnect() blocks: an interruptible connection is replaced instead");
  }
  Connection fresh = connect_with_retry(dsn_, policy, on_retry, session_);
  close();
  conn_ = fresh.conn_;
  fresh.conn_ = nullptr;
  prepared_on_server_.clear();
  for (const std::string& channel : std::set<std::string>(channels_)) listen(channel);
}

Connection connect_with_retry(const std::string& dsn, const BackoffPolicy& policy,
                              const std::function<void(int, const std::string&)>& on_retry,
                              const std::optional<SessionOptions>& session) {
  std::chrono::duration<double, std::milli> delay = policy.initial;
  for (int attempt = 1;; ++attempt) {
    try {
      return session ? Connection(dsn, *session) : Connection(dsn);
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

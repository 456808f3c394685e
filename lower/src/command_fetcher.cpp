#include "relay/lower/command_fetcher.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "relay/cli/cli.hpp"
#include "relay/db/command_sql.hpp"
#include "relay/lower/login_check.hpp"

namespace relay::lower {

namespace {

using SteadyClock = std::chrono::steady_clock;

// SQLSTATEs of a schema that lacks what this build uses.
constexpr const char* kUndefinedTable = "42P01";
constexpr const char* kUndefinedColumn = "42703";

int milliseconds_until(SteadyClock::time_point t) {
  const auto left = t - SteadyClock::now();
  if (left <= SteadyClock::duration::zero()) return 0;
  return static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(left).count());
}

}  // namespace

CommandFetcher::CommandFetcher(boost::asio::io_context& io, CommandFetcherOptions options,
                               CommandFetcherHandlers handlers)
    : io_(io),
      options_(std::move(options)),
      handlers_(std::move(handlers)),
      robot_payload_(std::to_string(options_.robot_id)) {
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  stop_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0 || stop_fd_ < 0) {
    throw std::runtime_error(std::string("command fetcher: eventfd: ") + std::strerror(errno));
  }
}

CommandFetcher::~CommandFetcher() {
  stop();
  ::close(wake_fd_);
  ::close(stop_fd_);
}

void CommandFetcher::start() {
  if (thread_.joinable()) return;
  stopping_ = false;
  // spdlog makes its registry on first use behind a static guard whose fast path is inside the
  // uninstrumented libspdlog; made here, before the thread exists, the thread's first log is
  // ordered after it for ThreadSanitizer as it already is for the hardware.
  spdlog::default_logger_raw();
  thread_ = std::thread([this] { run(); });
}

void CommandFetcher::stop() {
  if (!thread_.joinable()) return;
  stopping_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(stop_fd_, &one, sizeof one);
  wake();
  thread_.join();
  std::uint64_t count = 0;
  [[maybe_unused]] const ssize_t r = ::read(stop_fd_, &count, sizeof count);
  store_.reset();
  conn_.reset();
}

std::uint64_t CommandFetcher::resume(std::int64_t floor, SeqRanges handled, bool fetch_now) {
  std::uint64_t generation = 0;
  {
    const std::lock_guard lock(mutex_);
    generation = ++next_generation_;
    pending_ = Snapshot{generation, floor, std::move(handled), fetch_now};
  }
  wake();
  return generation;
}

CommandFetcherStats CommandFetcher::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

void CommandFetcher::wake() {
  const std::uint64_t one = 1;
  // A full counter already means "wake up"; nothing else can fail on an eventfd we own.
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);
}

void CommandFetcher::drain_wake() {
  std::uint64_t count = 0;
  [[maybe_unused]] const ssize_t n = ::read(wake_fd_, &count, sizeof count);
  const std::lock_guard lock(mutex_);
  if (pending_) {
    // A newer cursor replaces whatever the thread held, including one a fetch is waiting on.
    fetch_wanted_ = fetch_wanted_ || pending_->fetch_now;
    snapshot_ = std::move(pending_);
    pending_.reset();
  }
}

template <class F>
void CommandFetcher::post(F&& f) {
  boost::asio::post(io_, [alive = std::weak_ptr<int>(alive_), f = std::forward<F>(f)]() mutable {
    if (alive.lock()) f();
  });
}

void CommandFetcher::post_fatal(FatalKind kind, std::string message) {
  // Only the text crosses threads; the exception is made on the loop's thread. An exception
  // object made here would be shared through libstdc++'s reference counts, which the thread
  // sanitizer cannot see, and whichever thread dropped the last reference would free it.
  post([h = handlers_.fatal, kind, message = std::move(message)] {
    if (kind == FatalKind::kUsage) {
      h(std::make_exception_ptr(cli::UsageError(message)));
    } else {
      h(std::make_exception_ptr(std::runtime_error(message)));
    }
  });
}

void CommandFetcher::run() {
  auto backoff = options_.retry_initial;
  while (!stopping_) {
    drain_wake();
    if (!conn_) {
      try {
        connect();
        backoff = options_.retry_initial;
      } catch (const db::Interrupted&) {
        break;
      } catch (const cli::UsageError& e) {
        post_fatal(FatalKind::kUsage, e.what());
        break;
      } catch (const db::DbError& e) {
        const bool schema = e.sqlstate() == kUndefinedTable || e.sqlstate() == kUndefinedColumn;
        const db::ConnectFailure kind = db::classify_connect_failure(e.what());
        store_.reset();
        conn_.reset();
        if (schema) {
          // Reachable, but older than this relay-lower: retrying cannot help, and moving
          // without acks or history is not an option.
          post_fatal(FatalKind::kRuntime, "the database's schema is older than relay-lower (" +
                                              db::one_line(e.what()) + "): run relay-db migrate");
          break;
        }
        if (!ever_connected_ && kind == db::ConnectFailure::kConfiguration) {
          post_fatal(FatalKind::kUsage, db::one_line(e.what()));
          break;
        }
        if (!ever_connected_ && kind == db::ConnectFailure::kRefused) {
          post_fatal(FatalKind::kRuntime, db::one_line(e.what()));
          break;
        }
        {
          const std::lock_guard lock(mutex_);
          ++stats_.failures;
        }
        post([h = handlers_.failed,
              f = FetcherFailure{FetcherFailure::What::kConnect, e.what(), kind}] { h(f); });
        sleep_for(backoff);
        backoff = std::min(std::chrono::duration_cast<std::chrono::milliseconds>(backoff * 2),
                           options_.retry_max);
        continue;
      }
    }
    const auto now = SteadyClock::now();
    const bool due = fetch_wanted_ || now >= next_poll_;
    if (due && snapshot_) {
      fetch();
      continue;
    }
    // Nothing to read with yet (the loop is planning) or not time yet: wait for the loop, a
    // notification or the poll period.
    wait_for_reason(snapshot_ ? next_poll_ : SteadyClock::time_point::max());
  }
}

void CommandFetcher::connect() {
  {
    const std::lock_guard lock(mutex_);
    ++stats_.connects;
  }
  conn_.emplace(options_.dsn, options_.session, stop_fd_);
  conn_->set_reply_limit(options_.reply_limit);
  const LoginCheck check = check_login(*conn_);
  if (const std::optional<std::string> refusal = login_refusal(check, options_.robot_id)) {
    throw cli::UsageError(*refusal);
  }
  if (!check.mapped_robot && !ever_connected_) {
    spdlog::warn(
        "login {0} is no robot's login and bypasses row-level security: it could read and ack "
        "any robot's commands; give robot {1} a login of its own (relay-db add-login robot NAME "
        "--robot {1})",
        check.login, options_.robot_id);
  }
  store_.emplace(*conn_, options_.robot_id);
  FetcherSession session;
  session.acked_seq = store_->last_handled_seq();
  if (options_.notify) conn_->listen(db::kCommandsChannel);
  session.login = conn_->user();
  session.server = conn_->redacted_dsn();
  if (const std::string protocol = conn_->tls_protocol(); !protocol.empty()) {
    session.tls = protocol + " " + conn_->tls_cipher();
  }
  ever_connected_ = true;
  // The loop answers with resume(): until then there is no cursor to read with.
  snapshot_.reset();
  fetch_wanted_ = false;
  next_poll_ = SteadyClock::now();
  post([h = handlers_.connected, session] { h(session); });
}

void CommandFetcher::drop(const std::string& why) {
  store_.reset();
  conn_.reset();
  {
    const std::lock_guard lock(mutex_);
    ++stats_.failures;
  }
  post([h = handlers_.failed, f = FetcherFailure{FetcherFailure::What::kLost, why,
                                                 db::classify_connect_failure(why)}] { h(f); });
}

void CommandFetcher::fetch() {
  fetch_wanted_ = false;
  next_poll_ = SteadyClock::now() + options_.poll_period;
  try {
    FetchResult result;
    result.generation = snapshot_->generation;
    result.commands = store_->fetch(snapshot_->floor, snapshot_->handled, options_.fetch_limit);
    {
      const std::lock_guard lock(mutex_);
      ++stats_.fetches;
    }
    snapshot_.reset();
    post([h = handlers_.fetched, r = std::move(result)]() mutable { h(std::move(r)); });
  } catch (const db::Interrupted&) {
    stopping_ = true;
  } catch (const db::ConnectionError& e) {
    drop(e.what());
  } catch (const db::DbError& e) {
    // Refused (e.g. privileges): not a connection problem, but the robot cannot make progress
    // either; the next poll period tries again.
    const std::lock_guard lock(mutex_);
    ++stats_.failures;
    post([h = handlers_.failed, f = FetcherFailure{FetcherFailure::What::kStatement, e.what(),
                                                   db::ConnectFailure::kTransient}] { h(f); });
  }
}

void CommandFetcher::take_notifications() {
  try {
    while (auto n = conn_->next_notification()) {
      {
        const std::lock_guard lock(mutex_);
        ++stats_.notifications;
      }
      if (n->payload == robot_payload_) fetch_wanted_ = true;
    }
  } catch (const db::ConnectionError& e) {
    drop(e.what());
  }
}

void CommandFetcher::wait_for_reason(SteadyClock::time_point until) {
  const int sock = options_.notify && conn_ ? conn_->socket() : -1;
  pollfd fds[2] = {{wake_fd_, POLLIN, 0}, {sock, POLLIN, 0}};
  const int timeout = until == SteadyClock::time_point::max() ? -1 : milliseconds_until(until);
  const int n = ::poll(fds, sock >= 0 ? 2 : 1, timeout);
  if (n <= 0) return;  // the period passed, or EINTR: the caller looks again
  if ((fds[0].revents & POLLIN) != 0) drain_wake();
  if (sock >= 0 && fds[1].revents != 0) take_notifications();
}

void CommandFetcher::sleep_for(std::chrono::milliseconds delay) {
  pollfd fd{wake_fd_, POLLIN, 0};
  const auto until = SteadyClock::now() + delay;
  while (!stopping_) {
    const int timeout = milliseconds_until(until);
    if (timeout == 0) return;
    if (::poll(&fd, 1, timeout) > 0) drain_wake();
  }
}

}  // namespace relay::lower

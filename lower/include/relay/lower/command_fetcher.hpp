#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "relay/db/session_options.hpp"
#include "relay/db/tls_policy.hpp"
#include "relay/lower/command_store.hpp"
#include "relay/lower/seq_ranges.hpp"

namespace relay::lower {

struct CommandFetcherOptions {
  std::string dsn;
  std::int32_t robot_id = 1;
  std::chrono::milliseconds poll_period{100};
  bool notify = true;
  int fetch_limit = 64;
  db::SessionOptions session;
  // A fetch with no reply for this long drops the connection and opens a new one (a new
  // connection gets through as soon as the link is back; an old one waits for the kernel's
  // retransmission backoff).
  std::chrono::milliseconds reply_limit{1000};
  std::chrono::milliseconds retry_initial{100};
  std::chrono::milliseconds retry_max{1000};
};

struct FetcherSession {
  std::string login;
  std::string server;  // the DSN, redacted
  std::string tls;     // "TLSv1.3 TLS_AES_256_GCM_SHA384", or "" for an unencrypted session
  std::int64_t acked_seq = 0;
};

// One fetch's rows and the cursor generation they were read for.
struct FetchResult {
  std::uint64_t generation = 0;
  FetchedCommands commands;
};

struct FetcherFailure {
  enum class What {
    kConnect,    // no session could be opened (retried with backoff)
    kLost,       // the session broke or stopped answering (reconnected at once)
    kStatement,  // the server refused the fetch itself (tried again next poll period)
  };
  What what = What::kConnect;
  std::string message;
  db::ConnectFailure kind = db::ConnectFailure::kTransient;
};

// Everything the fetcher tells the loop, called on the loop's io_context in the order it
// happened. `fatal` carries what no retry can cure (a login for another robot, a schema older
// than this build, a TLS setup that cannot work): the loop rethrows it.
struct CommandFetcherHandlers {
  std::function<void(const FetcherSession&)> connected;
  std::function<void(FetchResult)> fetched;
  std::function<void(const FetcherFailure&)> failed;
  std::function<void(std::exception_ptr)> fatal;
};

struct CommandFetcherStats {
  std::int64_t fetches = 0;
  std::int64_t notifications = 0;
  std::int64_t connects = 0;
  std::int64_t failures = 0;
};

// The robot's read path on a thread and a connection of its own, so no wait for the network
// (a connect, a fetch on a link that dropped silently, a LISTEN socket) ever runs on the CAN
// loop, whose watchdog and master heartbeat must keep their period. Every wait here polls the
// socket and a wake-up descriptor, so stop() returns at once whatever the link is doing.
//
// The loop owns the cursor: after planning a fetch it calls resume() with the cursor's new
// state, and the fetcher reads with that state on the next reason to (the poll period, a
// NOTIFY for this robot, or at once when older rows wait). A fetch read for an older state
// than the loop's current one carries an older generation and is discarded by the loop.
class CommandFetcher {
 public:
  CommandFetcher(boost::asio::io_context& io, CommandFetcherOptions options,
                 CommandFetcherHandlers handlers);
  ~CommandFetcher();
  CommandFetcher(const CommandFetcher&) = delete;
  CommandFetcher& operator=(const CommandFetcher&) = delete;

  void start();
  void stop();

  // The cursor after the last plan; returns the generation fetches for it will carry.
  std::uint64_t resume(std::int64_t floor, SeqRanges handled, bool fetch_now);

  CommandFetcherStats stats() const;

 private:
  struct Snapshot {
    std::uint64_t generation = 0;
    std::int64_t floor = 0;
    SeqRanges handled;
    bool fetch_now = false;
  };

  void run();
  void connect();
  void fetch();
  void take_notifications();
  void wait_for_reason(std::chrono::steady_clock::time_point until);
  void sleep_for(std::chrono::milliseconds delay);
  void drain_wake();
  void wake();
  void drop(const std::string& why);
  template <class F>
  void post(F&& f);
  // A usage error exits 2 with the fix to make; a runtime error exits 1.
  enum class FatalKind { kUsage, kRuntime };
  void post_fatal(FatalKind kind, std::string message);

  boost::asio::io_context& io_;
  CommandFetcherOptions options_;
  CommandFetcherHandlers handlers_;
  int wake_fd_ = -1;  // resume() and stop(): look at pending_ and stopping_
  int stop_fd_ = -1;  // stop() only: ends any wait inside libpq (db::Interrupted)
  std::thread thread_;
  std::atomic<bool> stopping_{false};

  mutable std::mutex mutex_;  // guards pending_, next_generation_ and stats_
  std::optional<Snapshot> pending_;
  std::uint64_t next_generation_ = 0;
  CommandFetcherStats stats_;

  // The thread's own state.
  std::optional<db::Connection> conn_;
  std::optional<CommandStore> store_;
  std::optional<Snapshot> snapshot_;  // none while the loop plans the last fetch
  bool fetch_wanted_ = false;
  bool ever_connected_ = false;
  std::chrono::steady_clock::time_point next_poll_{};
  std::string robot_payload_;
  // Handlers still pending on the loop check this, so none runs after the fetcher is gone.
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);
};

}  // namespace relay::lower

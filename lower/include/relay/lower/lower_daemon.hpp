#pragma once

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "relay/db/session_options.hpp"
#include "relay/lower/command_cursor.hpp"
#include "relay/lower/command_fetcher.hpp"
#include "relay/lower/command_selector.hpp"
#include "relay/lower/command_store.hpp"
#include "relay/lower/command_validator.hpp"
#include "relay/lower/motion_output.hpp"
#include "relay/lower/record_writer.hpp"
#include "relay/lower/wheel_odometry.hpp"

namespace relay::lower {

struct LowerDaemonOptions {
  std::int32_t robot_id = 1;
  std::string dsn;
  std::chrono::milliseconds poll_period{100};
  bool notify = true;
  std::chrono::milliseconds db_timeout{500};
  std::chrono::milliseconds feedback_period{100};
  // Rows per fetch, each fetch judged in one turn of the loop: a backlog with no valid row is
  // read in turns of this size, the next fetched while the loop runs, so the CAN loop and the
  // heartbeat the drives watch are never held up for long (an Ed25519 verification costs about
  // 0.1 ms on the robot-class machine here: 64 rows with bad signatures, 7 ms).
  int fetch_limit = 64;
  // Both connections' timeouts and keepalives, and how long a fetch may go unanswered before
  // its connection is replaced.
  db::SessionOptions session;
  std::chrono::milliseconds reply_limit{1000};
  // How often rows committed below the handled seqs are looked for (on the record writer's
  // thread), and how many seqs below the last handled one that looks at.
  std::chrono::milliseconds late_row_sweep_period{5000};
  std::int64_t late_row_sweep_window = 20000;
};

struct LowerCounters {
  std::int64_t polls = 0;
  std::int64_t notifications = 0;
  std::int64_t executed = 0;
  std::int64_t rejected = 0;
  std::int64_t superseded = 0;  // rows stored superseded so far (ranges and late rows)
  std::int64_t expired = 0;
  std::int64_t watchdog_stops = 0;
  std::int64_t db_errors = 0;
};

// The lower computer's loop on one io_context: the robot's commands are read every poll_period
// (and at once when a NOTIFY arrives), newest first, by a CommandFetcher on a thread of its own;
// the loop drives the newest valid one, acks every row (everything older than the one that
// runs superseded in one statement), records motor feedback, and stops the wheels when the
// running command's lease expires or no fetch has answered for db_timeout. Acks and feedback
// are stored by a RecordWriter, so neither a query nor a commit ever runs on this loop and a
// dead link cannot delay the watchdog or the CAN heartbeat. At connect the login is checked
// against the robot id (a mismatch is a cli::UsageError: exit 2).
class LowerDaemon {
 public:
  LowerDaemon(boost::asio::io_context& io, LowerDaemonOptions options, CommandValidator validator,
              MotionOutput& output);
  ~LowerDaemon();
  LowerDaemon(const LowerDaemon&) = delete;
  LowerDaemon& operator=(const LowerDaemon&) = delete;

  void start();
  void stop();

  // Latest measured state of one wheel (1..4). The history keeps one sample per wheel per
  // feedback_period (the drives report far more often), plus every fault as it happens; every
  // report also moves the odometry, stored once per feedback_period.
  void record_feedback(int wheel, double velocity_rpm, std::optional<double> target_rpm,
                       std::optional<int> statusword, std::optional<int> fault_code,
                       std::string fault_text);

  // One line of the robot's history in robot_events (stored when the database is reachable,
  // with the time it happened): event is one of the kinds schema/005_robot_events.sql lists.
  void record_event(std::string event, std::string detail);

  LowerCounters counters() const;
  // -1 until the first connection has read it from the database.
  std::int64_t last_handled_seq() const { return cursor_ ? cursor_->floor() : -1; }
  bool database_ok() const { return connected_; }
  // The TLS protocol and cipher of the fetch session ("" when unencrypted or not connected).
  const std::string& session_tls() const { return tls_; }

 private:
  void on_connected(const FetcherSession& session);
  void on_fetched(FetchResult result);
  void on_failed(const FetcherFailure& failure);
  void schedule_sweep();
  void queue_sweep();
  void handle_plan(BatchPlan plan, TimePoint received_at, TimePoint db_now);
  void flush_acks();
  void on_watchdog();
  void flush_feedback();
  void hand_over_feedback();

  boost::asio::io_context& io_;
  LowerDaemonOptions options_;
  CommandValidator validator_;
  MotionOutput& output_;
  boost::asio::steady_timer watchdog_timer_;
  boost::asio::steady_timer feedback_timer_;
  boost::asio::steady_timer sweep_timer_;

  std::optional<CommandFetcher> fetcher_;  // the read path: its own thread and connection
  std::optional<RecordWriter> records_;    // acks and feedback: their own thread and connection
  std::optional<CommandCursor> cursor_;    // unknown until the first successful connection
  std::uint64_t generation_ = 0;           // of the cursor state the fetcher last got
  bool connected_ = false;
  std::string tls_;
  // fault_resets whose acks wait for the drives: the late-row sweep must not take their seqs.
  std::set<std::int64_t> resets_pending_;
  std::int64_t superseded_stored_ = 0;  // by record writers already gone
  std::vector<AckItem> pending_acks_;
  std::vector<FeedbackRow> pending_feedback_;
  std::array<std::optional<FeedbackRow>, 4> latest_feedback_;
  WheelOdometry odometry_;
  bool odometry_moved_ = false;  // a wheel reported since the last odometry row
  std::optional<std::chrono::steady_clock::time_point> lease_deadline_;
  std::int64_t lease_seq_ = 0;
  std::chrono::steady_clock::time_point last_db_ok_;
  bool stopped_for_db_ = false;
  bool running_ = false;
  LowerCounters counters_;
};

}  // namespace relay::lower

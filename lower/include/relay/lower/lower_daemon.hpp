#pragma once

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/lower/command_cursor.hpp"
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
  // Rows per fetch, and rows judged per turn of the loop at most: a backlog with no valid row
  // is read in turns of this size, each posted at once after the last, so the CAN loop and the
  // heartbeat the drives watch are never held up for long (an Ed25519 verification costs about
  // 0.1 ms on the robot-class machine here: 256 rows with bad signatures, 27 ms).
  int fetch_limit = 64;
  int rows_per_turn = 256;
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

// The lower computer's loop on one io_context: poll the robot's commands every poll_period (and
// at once when a NOTIFY arrives), newest first; drive the newest valid one, ack every row
// (everything older than the one that runs superseded in one statement), record motor
// feedback, and stop the wheels when the running command's lease expires or the database has
// not answered for db_timeout. Acks and feedback are stored by a RecordWriter, so no commit
// ever runs on this loop. At connect the login is checked against the robot id (a mismatch is
// a cli::UsageError: exit 2).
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
  bool database_ok() const { return store_.has_value(); }

 private:
  void schedule_poll(std::chrono::milliseconds delay);
  void poll();
  // Reads one turn's worth of rows; true when older rows still wait (the next turn is posted).
  bool read_commands();
  void check_login();
  void schedule_sweep();
  void queue_sweep();
  bool ensure_connected();
  void drop_connection(const std::string& why);
  void arm_notify();
  void drain_notifications();
  // Reads what the server sent; true when a notification was for this robot.
  bool take_notifications();
  void handle_plan(BatchPlan plan, TimePoint received_at, TimePoint db_now);
  void flush_acks();
  void on_watchdog();
  void flush_feedback();
  void hand_over_feedback();

  boost::asio::io_context& io_;
  LowerDaemonOptions options_;
  CommandValidator validator_;
  MotionOutput& output_;
  boost::asio::steady_timer poll_timer_;
  boost::asio::steady_timer watchdog_timer_;
  boost::asio::steady_timer feedback_timer_;
  boost::asio::steady_timer sweep_timer_;
  std::optional<boost::asio::posix::stream_descriptor> notify_socket_;

  std::optional<db::Connection> conn_;
  std::optional<CommandStore> store_;    // the fetch path: this thread, LISTEN, no commits
  std::optional<RecordWriter> records_;  // acks and feedback: their own thread and connection
  std::optional<CommandCursor> cursor_;  // unknown until the first successful connection
  bool continuation_posted_ = false;     // the next turn of a backlog is queued on the loop
  bool login_warned_ = false;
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
  std::string robot_payload_;  // the NOTIFY payload that means this robot
  bool stopped_for_db_ = false;
  bool running_ = false;
  LowerCounters counters_;
};

}  // namespace relay::lower

#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "relay/db/session_options.hpp"
#include "relay/lower/command_store.hpp"

namespace relay::lower {

struct RecordWriterOptions {
  // Feedback, odometry and events are history, not safety: past this many waiting rows (of
  // each) the oldest are dropped (counted) so a long outage cannot exhaust the robot's memory.
  // Acks are never dropped.
  std::size_t max_pending_feedback = 4000;
  std::chrono::milliseconds retry_initial{50};
  std::chrono::milliseconds retry_max{1000};
  // Timeouts and keepalives of the writer's session (none: libpq's defaults).
  std::optional<db::SessionOptions> session;
};

struct RecordWriterStats {
  std::int64_t acks_written = 0;        // individual acks handed to the server
  std::int64_t superseded_rows = 0;     // rows acked superseded by a SupersededRange
  std::int64_t late_rows = 0;           // rows acked superseded by a LateRowSweep
  std::int64_t acks_clock_refused = 0;  // stored with the database's clock instead
  std::int64_t feedback_written = 0;
  std::int64_t feedback_dropped = 0;  // feedback and odometry rows
  std::int64_t odometry_written = 0;
  std::int64_t events_written = 0;
  std::int64_t errors = 0;
};

// Stores the robot's acks, events, motor feedback and odometry on a thread and a connection of its
// own. A commit waits for the server's WAL flush (milliseconds, and more on a busy disk); on the
// CAN loop that wait would delay the next command and the master heartbeat the drives supervise.
// Acks go first, in the order they were added (a FIFO: an individual ack is stored before a
// range that covers its seq), and are retried until stored (every statement is idempotent);
// during an outage everything waits here and the writer reconnects with backoff. A batch the
// server refuses (not a lost connection) is stored one ack at a time, and an ack refused alone
// (its times too far from the database's clock) is stored with the database's clock and the
// refusal in its reason: acks are never dropped, and never block the ones after them.
class RecordWriter {
 public:
  RecordWriter(std::string dsn, std::int32_t robot_id, RecordWriterOptions options = {});
  // flush() with a short limit, then stops the thread; what is still waiting is logged.
  ~RecordWriter();
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;

  void add_acks(std::vector<AckItem> acks);
  void add_feedback(std::vector<FeedbackRow> rows);
  void add_odometry(std::vector<OdometryRow> rows);
  void add_event(EventRow event);
  // Waits until everything added so far is stored; false when `limit` passed first.
  bool flush(std::chrono::milliseconds limit);
  RecordWriterStats stats() const;

 private:
  void run();

  std::string dsn_;
  std::int32_t robot_id_;
  RecordWriterOptions options_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::deque<AckItem> acks_;
  std::deque<FeedbackRow> feedback_;
  std::deque<OdometryRow> odometry_;
  std::deque<EventRow> events_;
  bool busy_ = false;  // the thread holds a batch it has not stored yet
  bool stop_ = false;
  RecordWriterStats stats_;
  std::thread thread_;
};

}  // namespace relay::lower

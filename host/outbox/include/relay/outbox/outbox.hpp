#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/db/session_options.hpp"
#include "relay/outbox/host_run.hpp"
#include "relay/outbox/records.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::outbox {

struct OutboxOptions {
  std::string dsn;
  // Sensor rows wait at most this long before they are written together.
  std::chrono::milliseconds flush_period{50};
  // Rows per table per transaction.
  std::size_t batch_rows = 400;
  // Memory bound while the database is away. Past it the OLDEST sensor rows (scans, then
  // detections) are dropped, counted and logged: the newest data is what a robot needs, and
  // history can tolerate a gap better than the host can tolerate unbounded memory.
  std::size_t max_sensor_rows = 20000;
  // Commands are bounded on their own and never displaced by sensor rows; a command older than
  // its lease is worthless anyway, so past this bound the oldest commands go.
  std::size_t max_commands = 1000;
  // Also store every scan in the paper's per-point table laser_points.
  bool paper_points = false;
  // The run this outbox writes for (start_host_run). With it, commands carry (run id, host_ref)
  // so a retried batch stores nothing twice, every sensor transaction records the run's
  // progress, and a clean stop marks the run stopped. Without it (tests of other parts) a
  // command batch whose commit reply was lost would be stored again.
  std::optional<HostRun> run;
  // Signs every command in the form it is stored; null: commands are stored unsigned.
  std::shared_ptr<const signing::CommandSigner> signer;
  // Timeouts and keepalives of the outbox's session (none: libpq's defaults). With them a link
  // that drops silently fails the transaction in flight within tcp_user_timeout; the batch
  // stays queued and is sent again on a new connection.
  std::optional<db::SessionOptions> session;
  db::BackoffPolicy reconnect{std::chrono::milliseconds(100), std::chrono::milliseconds(2000), 2.0,
                              1};
};

// Rows count as written once their transaction has committed, never before: a transaction that
// fails at COMMIT is retried, and its rows must not be counted twice.
struct OutboxCounters {
  std::int64_t commands_written = 0;
  std::int64_t scans_written = 0;
  std::int64_t points_written = 0;
  std::int64_t detections_written = 0;
  std::int64_t duplicates_skipped = 0;  // rows already stored (a retry after a lost reply)
  std::int64_t dropped_commands = 0;
  std::int64_t dropped_scans = 0;
  std::int64_t dropped_detections = 0;
  std::int64_t rejected_rows = 0;   // refused by the server as data errors, logged
  std::int64_t rejected_scans = 0;  // the scans among rejected_rows
  std::int64_t transactions = 0;
  std::int64_t connection_failures = 0;
  std::size_t queued = 0;
  bool run_stopped = false;  // the clean stop is recorded in host_runs
};

// The host's only path to the database. Producers (the laser and camera loops) push rows and
// never wait; one writer thread batches them. Sensor rows go with COPY into staging tables and
// from there into the real tables with `ON CONFLICT DO NOTHING`; commands go through the
// database's seq allocation (issue_commands). Either way a batch retried after a lost commit
// reply stores nothing twice. Commands go first, in a transaction of their own, and wake the
// writer at once: their latency is the robot's reaction time.
class Outbox {
 public:
  explicit Outbox(OutboxOptions options);
  ~Outbox();
  Outbox(const Outbox&) = delete;
  Outbox& operator=(const Outbox&) = delete;

  void start();
  // Stops accepting, writes what is queued for at most `drain`, records the run as stopped
  // (rows still queued count as dropped), then joins the writer.
  void stop(std::chrono::milliseconds drain = std::chrono::milliseconds(3000));

  // Non-blocking. False when the row displaced an older one because of the memory bound.
  // A command's host_ref is assigned here.
  bool push(ScanRecord scan);
  bool push(DetectionRecord detection);
  bool push(CommandRecord command);

  OutboxCounters counters() const;
  bool connected() const { return connected_.load(); }

 private:
  struct Batch {
    std::vector<CommandRecord> commands;
    std::vector<ScanRecord> scans;
    std::vector<DetectionRecord> detections;
    std::uint64_t commands_upto = 0, scans_upto = 0, detections_upto = 0;
  };
  template <typename T>
  struct Queued {
    std::uint64_t id;
    T record;
  };

  // What a sensor transaction stored.
  struct SensorWritten {
    std::int64_t scans = 0, points = 0, detections = 0, duplicates = 0;
  };

  void run();
  // Under the lock: drops the oldest sensor row when the bound is reached; false if it did.
  bool make_room_for_sensor_row();
  bool take(Batch& batch, bool commands_only);
  void commit(const Batch& batch);
  void write_commands(const std::vector<CommandRecord>& rows);
  void write_sensors(std::span<const ScanRecord> scans,
                     std::span<const DetectionRecord> detections);
  SensorWritten write_scans(db::Connection& conn, std::span<const ScanRecord> rows);
  SensorWritten write_detections(db::Connection& conn, std::span<const DetectionRecord> rows);
  // host_run_progress in the current transaction; `scans_now` are stored by it, `left` scans
  // will never be (a stop with rows still queued).
  void record_run_progress(db::Connection& conn, std::int64_t scans_now, bool stopped,
                           std::int64_t left = 0);
  void finish_run();
  void forget(const Batch& batch);
  bool ensure_connection();

  OutboxOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Queued<CommandRecord>> commands_;
  std::deque<Queued<ScanRecord>> scans_;
  std::deque<Queued<DetectionRecord>> detections_;
  std::uint64_t next_id_ = 1;
  std::int64_t next_host_ref_ = 1;
  std::int64_t scans_assigned_upto_ = 0;  // highest scan seq of the run pushed so far
  OutboxCounters counters_;
  bool stopping_ = false;
  std::chrono::steady_clock::time_point drain_deadline_{};
  std::thread writer_;
  std::optional<db::Connection> conn_;  // writer thread only
  std::atomic<bool> connected_{false};
};

}  // namespace relay::outbox

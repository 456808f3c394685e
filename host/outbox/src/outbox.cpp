#include "relay/outbox/outbox.hpp"

#include <spdlog/spdlog.h>

#include <optional>
#include <string>

#include "relay/db/array_text.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/staged_copy.hpp"
#include "relay/db/transaction.hpp"
#include "relay/outbox/command_issuer.hpp"
#include "relay/scan_packing.hpp"
#include "relay/scan_summary.hpp"
#include "relay/time_text.hpp"

namespace relay::outbox {

namespace {

// Staging tables (db::StagedCopy) live in the writer's session only and empty themselves at
// commit.
std::string create_staging_sql() {
  return db::StagedCopy::create_staging_sql("laser_scan_data", "outbox_scans") + ";" +
         db::StagedCopy::create_staging_sql("detections", "outbox_detections");
}

// bytea in COPY text: the hex form, whose backslash CopyWriter escapes.
std::string bytea_hex(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out = "\\x";
  out.reserve(2 + 2 * bytes.size());
  for (std::uint8_t b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

// Runs `body` in one transaction. A data error (the server refuses a row) rolls it back and
// returns false with the message; a lost connection propagates, so the caller keeps the batch
// queued and sends it again after reconnecting.
template <typename Body>
bool in_transaction(db::Connection& conn, std::string& error, Body&& body) {
  try {
    db::Transaction tx(conn);
    body();
    tx.commit();
    return true;
  } catch (const db::ConnectionError&) {
    throw;
  } catch (const db::DbError& e) {
    error = e.what();
    return false;
  }
}

// Drops from the front of a queue whatever a committed batch covered.
template <typename Q>
void forget_upto(Q& queue, std::uint64_t id) {
  while (!queue.empty() && queue.front().id <= id) queue.pop_front();
}

}  // namespace

Outbox::Outbox(OutboxOptions options) : options_(std::move(options)) {
  if (options_.run) scans_assigned_upto_ = options_.run->first_scan_seq - 1;
}

Outbox::~Outbox() {
  stop(std::chrono::milliseconds(0));
}

void Outbox::start() {
  std::lock_guard lock(mutex_);
  if (writer_.joinable()) return;
  stopping_ = false;
  // spdlog makes its registry on first use behind a static guard whose fast path is inside the
  // uninstrumented libspdlog; made here, before the thread exists, the thread's first log is
  // ordered after it for ThreadSanitizer as it already is for the hardware.
  spdlog::default_logger_raw();
  writer_ = std::thread([this] { run(); });
}

void Outbox::stop(std::chrono::milliseconds drain) {
  {
    std::lock_guard lock(mutex_);
    if (!writer_.joinable()) return;
    stopping_ = true;
    drain_deadline_ = std::chrono::steady_clock::now() + drain;
  }
  wake_.notify_all();
  writer_.join();
  const OutboxCounters c = counters();
  if (c.queued > 0) {
    spdlog::warn("outbox stopped with {} rows not written (database unreachable)", c.queued);
  }
}

bool Outbox::push(CommandRecord command) {
  bool kept = true;
  {
    std::lock_guard lock(mutex_);
    if (commands_.size() >= options_.max_commands) {
      commands_.pop_front();
      ++counters_.dropped_commands;
      kept = false;
    }
    command.host_ref = next_host_ref_++;
    commands_.push_back({next_id_++, std::move(command)});
  }
  wake_.notify_one();  // a command is written at once, not at the next flush period
  return kept;
}

bool Outbox::make_room_for_sensor_row() {
  if (scans_.size() + detections_.size() < options_.max_sensor_rows) return true;
  if (!scans_.empty()) {
    scans_.pop_front();
    ++counters_.dropped_scans;
  } else {
    detections_.pop_front();
    ++counters_.dropped_detections;
  }
  if ((counters_.dropped_scans + counters_.dropped_detections) % 1000 == 1) {
    spdlog::warn(
        "outbox full ({} sensor rows): dropping the oldest; {} scans and {} "
        "detections dropped so far",
        options_.max_sensor_rows, counters_.dropped_scans, counters_.dropped_detections);
  }
  return false;
}

bool Outbox::push(ScanRecord scan) {
  std::lock_guard lock(mutex_);
  // Assigned counts even if the scan is dropped later: its seq is spent either way.
  if (options_.run && scan.robot_id == options_.run->robot_id) {
    scans_assigned_upto_ = std::max(scans_assigned_upto_, scan.scan_seq);
  }
  const bool kept = make_room_for_sensor_row();
  scans_.push_back({next_id_++, std::move(scan)});
  return kept;
}

bool Outbox::push(DetectionRecord detection) {
  std::lock_guard lock(mutex_);
  const bool kept = make_room_for_sensor_row();
  detections_.push_back({next_id_++, std::move(detection)});
  return kept;
}

OutboxCounters Outbox::counters() const {
  std::lock_guard lock(mutex_);
  OutboxCounters c = counters_;
  c.queued = commands_.size() + scans_.size() + detections_.size();
  return c;
}

bool Outbox::take(Batch& batch, bool commands_only) {
  // Copies, not moves: rows leave the queue only once their transaction has committed.
  for (std::size_t i = 0; i < commands_.size() && i < options_.batch_rows; ++i) {
    batch.commands.push_back(commands_[i].record);
    batch.commands_upto = commands_[i].id;
  }
  if (!commands_only) {
    for (std::size_t i = 0; i < scans_.size() && i < options_.batch_rows; ++i) {
      batch.scans.push_back(scans_[i].record);
      batch.scans_upto = scans_[i].id;
    }
    for (std::size_t i = 0; i < detections_.size() && i < options_.batch_rows; ++i) {
      batch.detections.push_back(detections_[i].record);
      batch.detections_upto = detections_[i].id;
    }
  }
  return !batch.commands.empty() || !batch.scans.empty() || !batch.detections.empty();
}

void Outbox::forget(const Batch& batch) {
  forget_upto(commands_, batch.commands_upto);
  forget_upto(scans_, batch.scans_upto);
  forget_upto(detections_, batch.detections_upto);
}

bool Outbox::ensure_connection() {
  if (conn_ && conn_->ok()) return true;
  conn_.reset();
  connected_ = false;
  try {
    db::Connection conn = options_.session ? db::Connection(options_.dsn, *options_.session)
                                           : db::Connection(options_.dsn);
    conn.exec(create_staging_sql());
    conn_.emplace(std::move(conn));
    connected_ = true;
    spdlog::info("outbox connected to {}", conn_->redacted_dsn());
    return true;
  } catch (const db::DbError& e) {
    std::lock_guard lock(mutex_);
    if (counters_.connection_failures++ % 20 == 0) spdlog::warn("outbox: {}", e.what());
    return false;
  }
}

void Outbox::run() {
  auto next_sensor_flush = std::chrono::steady_clock::now();
  std::chrono::milliseconds backoff = options_.reconnect.initial;
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait_until(lock, next_sensor_flush, [&] { return stopping_ || !commands_.empty(); });
    const auto now = std::chrono::steady_clock::now();
    const bool sensors_due = now >= next_sensor_flush || stopping_;
    const bool empty = commands_.empty() && scans_.empty() && detections_.empty();
    if (stopping_ && (empty || now >= drain_deadline_)) break;
    Batch batch;
    if (!take(batch, !sensors_due)) {
      next_sensor_flush = now + options_.flush_period;
      continue;
    }
    lock.unlock();
    bool failed = false;
    if (ensure_connection()) {
      try {
        commit(batch);
      } catch (const db::ConnectionError& e) {
        failed = true;
        spdlog::warn("outbox: {}; rows stay queued", e.what());
        conn_.reset();
        connected_ = false;
      }
    } else {
      failed = true;
    }
    lock.lock();
    if (failed) {
      // Wait before the next attempt, but wake for stop so shutdown is not delayed.
      wake_.wait_for(lock, backoff, [&] { return stopping_; });
      backoff = std::min(std::chrono::duration_cast<std::chrono::milliseconds>(
                             backoff * options_.reconnect.multiplier),
                         options_.reconnect.max);
      continue;
    }
    backoff = options_.reconnect.initial;
    forget(batch);
    if (sensors_due) next_sensor_flush = std::chrono::steady_clock::now() + options_.flush_period;
  }
  lock.unlock();
  if (options_.run) finish_run();
  conn_.reset();
  connected_ = false;
}

void Outbox::commit(const Batch& batch) {
  if (!batch.commands.empty()) {
    write_commands(batch.commands);
    std::lock_guard lock(mutex_);
    forget_upto(commands_, batch.commands_upto);
  }
  if (!batch.scans.empty() || !batch.detections.empty())
    write_sensors(batch.scans, batch.detections);
}

void Outbox::write_commands(const std::vector<CommandRecord>& rows) {
  const signing::CommandSigner* signer = options_.signer.get();
  auto count = [&](const IssuedCommands& issued) {
    std::lock_guard lock(mutex_);
    counters_.commands_written += issued.written;
    counters_.duplicates_skipped += issued.duplicates;
    ++counters_.transactions;
  };
  std::string error;
  IssuedCommands issued;
  if (in_transaction(*conn_, error,
                     [&] { issued = issue_commands(*conn_, rows, options_.run, signer); })) {
    count(issued);
    return;
  }
  // The batch was rolled back, seqs included. One refused command must not take the good ones
  // with it (nor wedge the queue behind it), so each goes again in a transaction of its own.
  if (rows.size() > 1) {
    spdlog::warn("outbox: a batch of {} commands was refused ({}); storing them one by one",
                 rows.size(), error);
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows.size() > 1 && in_transaction(*conn_, error, [&] {
          issued = issue_commands(*conn_, std::span(rows).subspan(i, 1), options_.run, signer);
        })) {
      count(issued);
      continue;
    }
    const Command& c = rows[i].command;
    spdlog::error("outbox: command for robot {} ({} {}, rule \"{}\") refused: {}", c.robot_id,
                  c.kind, c.mode_text, c.rule, error);
    std::lock_guard lock(mutex_);
    ++counters_.rejected_rows;
  }
}

void Outbox::write_sensors(std::span<const ScanRecord> scans,
                           std::span<const DetectionRecord> detections) {
  auto count = [&](const SensorWritten& w) {
    std::lock_guard lock(mutex_);
    counters_.scans_written += w.scans;
    counters_.points_written += w.points;
    counters_.detections_written += w.detections;
    counters_.duplicates_skipped += w.duplicates;
    ++counters_.transactions;
  };
  // One transaction: the rows and the run's progress that counts them commit together.
  auto attempt = [&](std::span<const ScanRecord> s, std::span<const DetectionRecord> d,
                     std::string& error) {
    SensorWritten w;
    const bool ok = in_transaction(*conn_, error, [&] {
      const SensorWritten ws = write_scans(*conn_, s);
      const SensorWritten wd = write_detections(*conn_, d);
      w = {ws.scans, ws.points, wd.detections, ws.duplicates + wd.duplicates};
      record_run_progress(*conn_, w.scans, false);
    });
    if (ok) count(w);
    return ok;
  };
  std::string error;
  if (attempt(scans, detections, error)) return;
  const std::size_t rows = scans.size() + detections.size();
  if (rows > 1) {
    spdlog::warn("outbox: a batch of {} sensor rows was refused ({}); storing them one by one",
                 rows, error);
  }
  // Row by row, so that only the refused rows are lost and counted.
  for (std::size_t i = 0; i < scans.size(); ++i) {
    if (rows > 1 && attempt(scans.subspan(i, 1), {}, error)) continue;
    spdlog::error("outbox: scan {} of robot {} refused: {}", scans[i].scan_seq, scans[i].robot_id,
                  error);
    std::lock_guard lock(mutex_);
    ++counters_.rejected_rows;
    ++counters_.rejected_scans;
  }
  for (std::size_t i = 0; i < detections.size(); ++i) {
    if (rows > 1 && attempt({}, detections.subspan(i, 1), error)) continue;
    spdlog::error("outbox: detection of frame {} of robot {} refused: {}", detections[i].frame_seq,
                  detections[i].robot_id, error);
    std::lock_guard lock(mutex_);
    ++counters_.rejected_rows;
  }
}

void Outbox::record_run_progress(db::Connection& conn, std::int64_t scans_now, bool stopped,
                                 std::int64_t left) {
  if (!options_.run) return;
  HostRunProgress p;
  {
    std::lock_guard lock(mutex_);
    p.scans_assigned_upto = scans_assigned_upto_;
    p.scans_written = counters_.scans_written + scans_now;
    p.scans_dropped = counters_.dropped_scans + counters_.rejected_scans + left;
    p.commands_written = counters_.commands_written;
  }
  p.stopped = stopped;
  record_progress(conn, *options_.run, p);
}

void Outbox::finish_run() {
  std::int64_t left = 0;
  {
    std::lock_guard lock(mutex_);
    for (const auto& q : scans_) {
      if (q.record.robot_id == options_.run->robot_id) ++left;
    }
  }
  std::string error = "database unreachable";
  try {
    if (ensure_connection() &&
        in_transaction(*conn_, error, [&] { record_run_progress(*conn_, 0, true, left); })) {
      std::lock_guard lock(mutex_);
      counters_.run_stopped = true;
      spdlog::info("outbox: host run {} stopped: {} scans written, {} dropped, {} commands",
                   options_.run->run_id, counters_.scans_written,
                   counters_.dropped_scans + counters_.rejected_scans + left,
                   counters_.commands_written);
      return;
    }
  } catch (const db::DbError& e) {
    error = e.what();
  }
  spdlog::warn("outbox: host run {} not recorded as stopped ({}); it shows as unclean",
               options_.run->run_id, error);
}

Outbox::SensorWritten Outbox::write_scans(db::Connection& conn, std::span<const ScanRecord> rows) {
  if (rows.empty()) return {};
  // Packed and summarized here, so the database stores each scan in one compact row without
  // decoding it (schema/010).
  db::StagedCopy staged(conn, "laser_scan_data", "outbox_scans",
                        "robot_id, scan_seq, host_time, sensor_time_ms, start_step, end_step, "
                        "angle_min_rad, angle_step_rad, points, valid_points, nearest_mm, "
                        "nearest_step, nearest_angle_rad, ranges_packed, intensities_packed, "
                        "sensor_time, clock_offset_ms, clock_drift_ppm",
                        18,
                        "NOT EXISTS (SELECT 1 FROM laser_scan_data d WHERE d.robot_id = "
                        "staged.robot_id AND d.scan_seq = staged.scan_seq)");
  db::CopyWriter& copy = staged.rows();
  for (const ScanRecord& s : rows) {
    const ScanSummary summary =
        summarize_scan(s.ranges_mm, s.start_step, s.angle_min_rad, s.angle_step_rad);
    copy.field(s.robot_id).field(s.scan_seq).field(to_timestamptz(s.host_time));
    copy.field(s.sensor_time_ms).field(s.start_step).field(s.end_step);
    copy.field(s.angle_min_rad).field(s.angle_step_rad);
    copy.field(summary.points).field(summary.valid_points);
    if (summary.has_nearest) {
      copy.field(summary.nearest_mm).field(summary.nearest_step).field(summary.nearest_angle_rad);
    } else {
      copy.null().null().null();
    }
    copy.field(bytea_hex(pack_scan_values(s.ranges_mm)));
    // No intensities recorded is NULL, not an empty packed array.
    copy.field(s.intensities.empty()
                   ? std::nullopt
                   : std::optional<std::string>(bytea_hex(pack_scan_values(s.intensities))));
    copy.field(s.sensor_time ? std::optional<std::string>(to_timestamptz(*s.sensor_time))
                             : std::nullopt);
    copy.field(s.clock_offset_ms).field(s.clock_drift_ppm);
    copy.end_row();
  }
  const std::int64_t inserted = staged.finish();
  std::int64_t points = 0;
  if (options_.paper_points) {
    // The paper's per-point rows are expanded by the server from the staged arrays: the same
    // data crosses the wire once.
    points = conn.exec(
                     "INSERT INTO laser_point_data (robot_id, scan_seq, step, data, "
                     "\"timestamp\", \"time\", host_time) SELECT s.robot_id, s.scan_seq, "
                     "s.start_step + r.i::integer - 1, r.v, s.sensor_time_ms, s.host_time::text, "
                     "s.host_time FROM outbox_scans s, "
                     "unnest(laser_values_unpack(s.ranges_packed)) WITH ORDINALITY AS r(v, i) "
                     "ON CONFLICT DO NOTHING")
                 .affected_rows();
  }
  return {inserted, points, 0, static_cast<std::int64_t>(rows.size()) - inserted};
}

Outbox::SensorWritten Outbox::write_detections(db::Connection& conn,
                                               std::span<const DetectionRecord> rows) {
  if (rows.empty()) return {};
  db::StagedCopy staged(conn, "detections", "outbox_detections",
                        "robot_id, frame_seq, kind, idx, \"time\", box_x, box_y, box_w, box_h, "
                        "corners, score, inliers",
                        12);
  db::CopyWriter& copy = staged.rows();
  for (const DetectionRecord& d : rows) {
    copy.field(d.robot_id).field(d.frame_seq).field(d.kind).field(d.idx);
    copy.field(to_timestamptz(d.time));
    for (int k = 0; k < 4; ++k) {
      copy.field(d.box ? std::optional((*d.box)[k]) : std::nullopt);
    }
    // No corners is NULL, not the empty array.
    copy.field(d.corners.empty() ? std::nullopt
                                 : std::optional<std::string>(db::format_array(d.corners)));
    copy.field(d.score).field(d.inliers);
    copy.end_row();
  }
  const std::int64_t inserted = staged.finish();
  return {0, 0, inserted, static_cast<std::int64_t>(rows.size()) - inserted};
}

}  // namespace relay::outbox

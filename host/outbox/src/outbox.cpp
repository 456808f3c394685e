#include "relay/outbox/outbox.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <charconv>

#include "relay/db/copy_writer.hpp"
#include "relay/db/staged_copy.hpp"
#include "relay/db/transaction.hpp"
#include "relay/shared/time_text.hpp"

namespace relay::outbox {

namespace {

// Staging tables (db::StagedCopy) live in the writer's session only and empty themselves at
// commit.
std::string create_staging_sql() {
  return db::StagedCopy::create_staging_sql("commands", "outbox_commands") + ";" +
         db::StagedCopy::create_staging_sql("laser_scans", "outbox_scans") + ";" +
         db::StagedCopy::create_staging_sql("detections", "outbox_detections");
}

template <typename T>
std::string int_array(const std::vector<T>& values) {
  std::string out = "{";
  std::array<char, 24> buf{};
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), values[i]);
    out.append(buf.data(), end);
  }
  return out + "}";
}

void optional_field(db::CopyWriter& copy, const std::optional<double>& v) {
  if (v) {
    copy.field(*v);
  } else {
    copy.null();
  }
}

// Drops from the front of a queue whatever a committed batch covered.
template <typename Q>
void forget_upto(Q& queue, std::uint64_t id) {
  while (!queue.empty() && queue.front().id <= id) queue.pop_front();
}

}  // namespace

Outbox::Outbox(OutboxOptions options) : options_(std::move(options)) {}

Outbox::~Outbox() {
  stop(std::chrono::milliseconds(0));
}

void Outbox::start() {
  std::lock_guard lock(mutex_);
  if (writer_.joinable()) return;
  stopping_ = false;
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
    db::Connection conn(options_.dsn);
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
  conn_.reset();
  connected_ = false;
}

void Outbox::commit(const Batch& batch) {
  // Data errors (a row the server refuses) are logged, counted and dropped: one bad row must
  // not wedge everything behind it. Connection errors propagate and the batch is retried.
  auto guarded = [&](const char* what, std::size_t rows, auto&& body) {
    if (rows == 0) return;
    try {
      db::Transaction tx(*conn_);
      body();
      tx.commit();
      std::lock_guard lock(mutex_);
      ++counters_.transactions;
    } catch (const db::ConnectionError&) {
      throw;
    } catch (const db::DbError& e) {
      spdlog::error("outbox: {} rows refused: {}", rows, e.what());
      std::lock_guard lock(mutex_);
      counters_.rejected_rows += static_cast<std::int64_t>(rows);
      (void)what;
    }
  };
  guarded("commands", batch.commands.size(), [&] { write_commands(*conn_, batch.commands); });
  if (!batch.commands.empty()) {
    std::lock_guard lock(mutex_);
    forget_upto(commands_, batch.commands_upto);
  }
  guarded("sensor", batch.scans.size() + batch.detections.size(), [&] {
    write_scans(*conn_, batch.scans);
    write_detections(*conn_, batch.detections);
  });
}

void Outbox::write_commands(db::Connection& conn, const std::vector<CommandRecord>& rows) {
  db::CopyWriter copy(conn,
                      "COPY outbox_commands (robot_id, seq, issued_at, expires_at, kind, mode, "
                      "speed_mps, vx_mps, vy_mps, wz_radps, rule) FROM STDIN",
                      11);
  for (const CommandRecord& r : rows) {
    const Command& c = r.command;
    copy.field(c.robot_id).field(c.seq).field(to_timestamptz(c.issued_at));
    copy.field(to_timestamptz(c.expires_at)).field(c.kind);
    if (c.mode_text.empty()) {
      copy.null();
    } else {
      copy.field(c.mode_text);
    }
    optional_field(copy, c.speed_mps);
    const bool twist = c.kind == kCommandKindTwist;
    optional_field(copy, twist ? std::optional(c.twist.vx_mps) : std::nullopt);
    optional_field(copy, twist ? std::optional(c.twist.vy_mps) : std::nullopt);
    optional_field(copy, twist ? std::optional(c.twist.wz_radps) : std::nullopt);
    copy.field(c.rule);
    copy.end_row();
  }
  copy.finish();
  // Rows already stored (the commit of an earlier attempt succeeded but its reply was lost)
  // are skipped; order by seq so the increasing-seq trigger sees them in order.
  const std::int64_t inserted =
      conn.exec(
              "INSERT INTO commands SELECT s.* FROM outbox_commands s WHERE NOT EXISTS "
              "(SELECT 1 FROM commands c WHERE c.robot_id = s.robot_id AND c.seq = s.seq) "
              "ORDER BY s.robot_id, s.seq")
          .affected_rows();
  std::lock_guard lock(mutex_);
  counters_.commands_written += inserted;
  counters_.duplicates_skipped += static_cast<std::int64_t>(rows.size()) - inserted;
}

void Outbox::write_scans(db::Connection& conn, const std::vector<ScanRecord>& rows) {
  if (rows.empty()) return;
  db::StagedCopy staged(conn, "laser_scans", "outbox_scans",
                        "robot_id, scan_seq, sensor_time_ms, host_time, start_step, end_step, "
                        "angle_min_rad, angle_step_rad, ranges_mm, intensities",
                        10);
  db::CopyWriter& copy = staged.rows();
  for (const ScanRecord& s : rows) {
    copy.field(s.robot_id).field(s.scan_seq).field(s.sensor_time_ms);
    copy.field(to_timestamptz(s.host_time)).field(s.start_step).field(s.end_step);
    copy.field(s.angle_min_rad).field(s.angle_step_rad).field(int_array(s.ranges_mm));
    if (s.intensities.empty()) {
      copy.null();
    } else {
      copy.field(int_array(s.intensities));
    }
    copy.end_row();
  }
  const std::int64_t inserted = staged.finish();
  std::int64_t points = 0;
  if (options_.paper_points) {
    // The paper's per-point rows are expanded by the server from the staged arrays: the same
    // data crosses the wire once.
    points = conn.exec(
                     "INSERT INTO laser_points (robot_id, scan_seq, step, data, \"timestamp\", "
                     "\"time\") SELECT s.robot_id, s.scan_seq, s.start_step + r.i::integer - 1, "
                     "r.v, s.sensor_time_ms, s.host_time::text FROM outbox_scans s, "
                     "unnest(s.ranges_mm) WITH ORDINALITY AS r(v, i) ON CONFLICT DO NOTHING")
                 .affected_rows();
  }
  std::lock_guard lock(mutex_);
  counters_.scans_written += inserted;
  counters_.points_written += points;
  counters_.duplicates_skipped += static_cast<std::int64_t>(rows.size()) - inserted;
}

void Outbox::write_detections(db::Connection& conn, const std::vector<DetectionRecord>& rows) {
  if (rows.empty()) return;
  db::StagedCopy staged(conn, "detections", "outbox_detections",
                        "robot_id, frame_seq, kind, idx, \"time\", box_x, box_y, box_w, box_h, "
                        "corners, score, inliers",
                        12);
  db::CopyWriter& copy = staged.rows();
  for (const DetectionRecord& d : rows) {
    copy.field(d.robot_id).field(d.frame_seq).field(d.kind).field(d.idx);
    copy.field(to_timestamptz(d.time));
    for (int k = 0; k < 4; ++k) {
      if (d.box) {
        copy.field((*d.box)[k]);
      } else {
        copy.null();
      }
    }
    if (d.corners.empty()) {
      copy.null();
    } else {
      std::string corners = "{";
      std::array<char, 32> buf{};
      for (std::size_t i = 0; i < d.corners.size(); ++i) {
        if (i) corners += ',';
        const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), d.corners[i]);
        corners.append(buf.data(), end);
      }
      copy.field(corners + "}");
    }
    optional_field(copy, d.score);
    if (d.inliers) {
      copy.field(*d.inliers);
    } else {
      copy.null();
    }
    copy.end_row();
  }
  const std::int64_t inserted = staged.finish();
  std::lock_guard lock(mutex_);
  counters_.detections_written += inserted;
  counters_.duplicates_skipped += static_cast<std::int64_t>(rows.size()) - inserted;
}

}  // namespace relay::outbox

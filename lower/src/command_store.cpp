#include "relay/lower/command_store.hpp"

#include <algorithm>

#include "relay/db/array_text.hpp"
#include "relay/db/command_sql.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/staged_copy.hpp"
#include "relay/db/transaction.hpp"
#include "relay/lower/number_text.hpp"
#include "relay/time_text.hpp"

namespace relay::lower {

namespace {

constexpr const char* kDatabaseClockSql =
    "SELECT trunc(extract(epoch FROM clock_timestamp()) * 1000000)::text";

// Individual acks, any number in one statement: one round trip for a batch of rejections.
constexpr const char* kAcksSql =
    "INSERT INTO command_acks (robot_id, seq, status, reason, received_at, executed_at) "
    "SELECT $1::integer, a.seq, a.status, a.reason, a.received_at, a.executed_at "
    "FROM unnest($2::bigint[], $3::text[], $4::text[], $5::timestamptz[], $6::timestamptz[]) "
    "AS a(seq, status, reason, received_at, executed_at) ON CONFLICT DO NOTHING";
constexpr const char* kAckSql =
    "INSERT INTO command_acks (robot_id, seq, status, reason, received_at, executed_at) "
    "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT DO NOTHING";
// The same ack timed by the database, for when the server refused the robot's times. Stored
// only while its command exists, so a row deleted meanwhile cannot block the acks after it.
constexpr const char* kAckDatabaseClockSql =
    "INSERT INTO command_acks (robot_id, seq, status, reason, received_at, executed_at) "
    "SELECT $1::integer, $2::bigint, $3::text, $4::text, clock_timestamp(), "
    "CASE WHEN $5::boolean THEN clock_timestamp() END "
    "WHERE EXISTS (SELECT 1 FROM commands WHERE robot_id = $1::integer AND seq = $2::bigint) "
    "ON CONFLICT DO NOTHING";
constexpr const char* kSupersedeSql =
    "INSERT INTO command_acks (robot_id, seq, status, reason, received_at) "
    "SELECT robot_id, seq, 'superseded', $4::text, $5::timestamptz FROM commands "
    "WHERE robot_id = $1::integer AND seq > $2::bigint AND seq < $3::bigint "
    "ON CONFLICT DO NOTHING";
constexpr const char* kSupersedeDatabaseClockSql =
    "INSERT INTO command_acks (robot_id, seq, status, reason, received_at) "
    "SELECT robot_id, seq, 'superseded', $4::text, clock_timestamp() FROM commands "
    "WHERE robot_id = $1::integer AND seq > $2::bigint AND seq < $3::bigint "
    "ON CONFLICT DO NOTHING";
// A set difference of two primary-key range scans, not a correlated NOT EXISTS: for a robot the
// planner has no statistics on yet, NOT EXISTS was planned as a nested loop whose inner scan read
// every ack of the robot for each command (seconds for a 10,000-row window, holding up every ack
// queued behind it). EXCEPT is linear whatever the estimates.
constexpr const char* kSweepSql =
    "INSERT INTO command_acks (robot_id, seq, status, reason, received_at) "
    "SELECT $1::integer, late.seq, 'superseded', $4::text, clock_timestamp() FROM "
    "(SELECT seq FROM commands WHERE robot_id = $1::integer AND seq <= $2::bigint "
    "AND seq > $3::bigint EXCEPT SELECT seq FROM command_acks WHERE robot_id = $1::integer "
    "AND seq <= $2::bigint AND seq > $3::bigint) AS late ON CONFLICT DO NOTHING";

TimePoint database_clock(std::string_view text) {
  const std::optional<std::int64_t> us = parse_int64(text);
  if (!us)
    throw db::DbError("the database clock is not a representable time: " + std::string(text));
  return TimePoint(std::chrono::microseconds(*us));
}

std::optional<std::string_view> optional_column(const db::Result& r, int row, int col) {
  if (r.is_null(row, col)) return std::nullopt;
  return r.text(row, col);
}

std::string with_refusal(const std::string& reason, const std::optional<std::string>& refused) {
  if (!refused) return reason;
  std::string why = db::one_line(*refused);
  if (why.size() > 240) why = why.substr(0, 240) + "...";
  return (reason.empty() ? "" : reason + " ") + "(robot clock refused: " + why + ")";
}

// No overflow: floor at 0, which is below every seq (seqs are > 0).
std::int64_t sweep_floor(const LateRowSweep& s) {
  std::int64_t lo = 0;
  if (__builtin_sub_overflow(s.upto_seq, s.window, &lo) || lo < 0) return 0;
  return lo;
}

}  // namespace

CommandStore::CommandStore(db::Connection& conn, std::int32_t robot_id)
    : conn_(conn), robot_id_(robot_id) {
  // Every float8 as its exact shortest text whatever a role setting says (PostgreSQL 12+), so
  // the speeds the robot verifies a signature over are the bits the host signed.
  conn_.exec("SET extra_float_digits = 3");
  prepare();
}

void CommandStore::ensure_staging() {
  if (staging_ready_) return;
  // History batches are retried after a lost connection; staging makes a repeat harmless.
  conn_.exec(db::StagedCopy::create_staging_sql("motor_feedback", "lower_feedback") + ";" +
             db::StagedCopy::create_staging_sql("odometry", "lower_odometry"));
  staging_ready_ = true;
}

void CommandStore::prepare() {
  conn_.prepare("lower_last_seq",
                "SELECT coalesce(max(seq), 0) FROM command_acks WHERE robot_id = $1");
  conn_.prepare("lower_fetch", db::kFetchCommandsSql);
  conn_.prepare("lower_acks", kAcksSql);
  conn_.prepare("lower_ack", kAckSql);
  conn_.prepare("lower_ack_db_clock", kAckDatabaseClockSql);
  conn_.prepare("lower_supersede", kSupersedeSql);
  conn_.prepare("lower_supersede_db_clock", kSupersedeDatabaseClockSql);
  conn_.prepare("lower_sweep", kSweepSql);
  conn_.prepare("lower_event",
                "INSERT INTO robot_events (robot_id, \"time\", event, detail) "
                "VALUES ($1, $2, $3, $4) ON CONFLICT DO NOTHING");
}

std::int64_t CommandStore::last_handled_seq() {
  return conn_.exec_prepared("lower_last_seq", db::Params().add(robot_id_)).int64(0, 0);
}

FetchedCommands CommandStore::fetch(std::int64_t after, const SeqRanges& handled, int limit) {
  db::Params p;
  p.add(robot_id_).add(after).add(limit).add(handled.lo_array()).add(handled.hi_array());
  db::Result r = conn_.exec_prepared("lower_fetch", p);
  FetchedCommands out;
  if (r.rows() == 0) {
    out.db_now = database_clock(conn_.exec(kDatabaseClockSql).text(0, 0));
    return out;
  }
  out.rows.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    CommandRowText t;
    t.seq = r.int64(i, 0);  // bigint NOT NULL: always converts
    t.issued_at_us = r.text(i, 1);
    t.expires_at_us = r.text(i, 2);
    t.kind = r.text(i, 3);
    t.mode = r.text(i, 4);
    t.speed_mps = optional_column(r, i, 5);
    t.vx_mps = optional_column(r, i, 6);
    t.vy_mps = optional_column(r, i, 7);
    t.wz_radps = optional_column(r, i, 8);
    t.rule = r.text(i, 9);
    t.key_id = r.text(i, 10);
    t.signature_hex = r.text(i, 11);
    out.rows.push_back(convert_command_row(robot_id_, t));
  }
  out.db_now = database_clock(r.text(r.rows() - 1, 12));
  // What the statement promises, enforced here rather than trusted to the server: newest first,
  // each seq once, all above `after`. The bookkeeping of handled seqs relies on it.
  std::sort(out.rows.begin(), out.rows.end(),
            [](const FetchedRow& a, const FetchedRow& b) { return a.command.seq > b.command.seq; });
  out.rows.erase(std::unique(out.rows.begin(), out.rows.end(),
                             [](const FetchedRow& a, const FetchedRow& b) {
                               return a.command.seq == b.command.seq;
                             }),
                 out.rows.end());
  std::erase_if(out.rows, [after](const FetchedRow& row) { return row.command.seq <= after; });
  return out;
}

AckCounts CommandStore::write_ack_rows(const std::vector<const AckRow*>& rows) {
  AckCounts counts;
  if (rows.empty()) return counts;
  db::ArrayText seqs, statuses, reasons, received, executed;
  for (const AckRow* a : rows) {
    seqs.add(a->seq);
    statuses.add(to_string(a->status));
    reasons.add(a->reason);
    received.add(to_timestamptz(a->received_at));
    executed.add(a->executed_at ? std::optional(to_timestamptz(*a->executed_at)) : std::nullopt);
  }
  db::Params p;
  p.add(robot_id_).add(seqs.str()).add(statuses.str());
  p.add(reasons.str()).add(received.str()).add(executed.str());
  conn_.exec_prepared("lower_acks", p);
  counts.acks = static_cast<std::int64_t>(rows.size());
  return counts;
}

AckCounts CommandStore::write_item(const AckItem& item, const std::optional<std::string>& refused) {
  AckCounts counts;
  if (const auto* a = std::get_if<AckRow>(&item)) {
    db::Params p;
    p.add(robot_id_).add(a->seq).add(to_string(a->status)).add(with_refusal(a->reason, refused));
    if (refused) {
      p.add(a->executed_at ? "true" : "false");
      conn_.exec_prepared("lower_ack_db_clock", p);
    } else {
      p.add(to_timestamptz(a->received_at));
      p.add(a->executed_at ? std::optional(to_timestamptz(*a->executed_at)) : std::nullopt);
      conn_.exec_prepared("lower_ack", p);
    }
    counts.acks = 1;
  } else if (const auto* range = std::get_if<SupersededRange>(&item)) {
    db::Params p;
    p.add(robot_id_).add(range->after_seq).add(range->below_seq);
    p.add(with_refusal(range->reason, refused));
    if (!refused) p.add(to_timestamptz(range->received_at));
    counts.superseded =
        conn_.exec_prepared(refused ? "lower_supersede_db_clock" : "lower_supersede", p)
            .affected_rows();
  } else {
    const auto& sweep = std::get<LateRowSweep>(item);
    db::Params p;
    p.add(robot_id_).add(sweep.upto_seq).add(sweep_floor(sweep));
    p.add("committed after seq " + std::to_string(sweep.upto_seq) + " had been handled");
    counts.late = conn_.exec_prepared("lower_sweep", p).affected_rows();
  }
  return counts;
}

AckCounts CommandStore::write_acks(const std::vector<AckItem>& items) {
  AckCounts total;
  if (items.empty()) return total;
  auto add = [&total](const AckCounts& c) {
    total.acks += c.acks;
    total.superseded += c.superseded;
    total.late += c.late;
  };
  db::Transaction tx(conn_);
  // Consecutive individual acks go in one statement; ranges and sweeps keep their place.
  std::vector<const AckRow*> run;
  for (const AckItem& item : items) {
    if (const auto* a = std::get_if<AckRow>(&item)) {
      run.push_back(a);
      continue;
    }
    add(write_ack_rows(run));
    run.clear();
    add(write_item(item, std::nullopt));
  }
  add(write_ack_rows(run));
  tx.commit();
  return total;
}

AckCounts CommandStore::write_ack(const AckItem& item, const std::optional<std::string>& refused) {
  db::Transaction tx(conn_);
  AckCounts counts = write_item(item, refused);
  tx.commit();
  return counts;
}

void CommandStore::write_feedback(const std::vector<FeedbackRow>& rows) {
  if (rows.empty()) return;
  ensure_staging();
  db::Transaction tx(conn_);
  db::StagedCopy staged(conn_, "motor_feedback", "lower_feedback",
                        "robot_id, \"time\", wheel, velocity_rpm, target_rpm, statusword, "
                        "fault_code, fault_text",
                        8);
  db::CopyWriter& copy = staged.rows();
  for (const FeedbackRow& f : rows) {
    copy.field(robot_id_).field(to_timestamptz(f.time)).field(f.wheel).field(f.velocity_rpm);
    copy.field(f.target_rpm).field(f.statusword).field(f.fault_code);
    // No fault text is NULL, not the empty string.
    copy.field(f.fault_text.empty() ? std::nullopt : std::optional<std::string>(f.fault_text));
    copy.end_row();
  }
  staged.finish();
  tx.commit();
}

void CommandStore::write_events(const std::vector<EventRow>& events) {
  if (events.empty()) return;
  db::Transaction tx(conn_);
  for (const EventRow& e : events) {
    conn_.exec_prepared(
        "lower_event",
        db::Params().add(robot_id_).add(to_timestamptz(e.time)).add(e.event).add(e.detail));
  }
  tx.commit();
}

void CommandStore::write_odometry(const std::vector<OdometryRow>& rows) {
  if (rows.empty()) return;
  ensure_staging();
  db::Transaction tx(conn_);
  db::StagedCopy staged(conn_, "odometry", "lower_odometry",
                        "robot_id, \"time\", x_m, y_m, theta_rad, vx_mps, vy_mps, wz_radps", 8);
  db::CopyWriter& copy = staged.rows();
  for (const OdometryRow& o : rows) {
    copy.field(robot_id_).field(to_timestamptz(o.time)).field(o.x_m).field(o.y_m);
    copy.field(o.theta_rad).field(o.twist.vx_mps).field(o.twist.vy_mps).field(o.twist.wz_radps);
    copy.end_row();
  }
  staged.finish();
  tx.commit();
}

}  // namespace relay::lower

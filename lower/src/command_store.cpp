#include "relay/lower/command_store.hpp"

#include "relay/db/command_sql.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/staged_copy.hpp"
#include "relay/db/transaction.hpp"
#include "relay/shared/time_text.hpp"

namespace relay::lower {

namespace {

TimePoint from_epoch_us(std::int64_t us) {
  return TimePoint(std::chrono::microseconds(us));
}

std::optional<double> optional_double(const db::Result& r, int row, int col) {
  if (r.is_null(row, col)) return std::nullopt;
  return r.float64(row, col);
}

}  // namespace

CommandStore::CommandStore(db::Connection& conn, std::int32_t robot_id)
    : conn_(conn), robot_id_(robot_id) {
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
  conn_.prepare("lower_ack",
                "INSERT INTO command_acks (robot_id, seq, status, reason, received_at, "
                "executed_at) VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT DO NOTHING");
  conn_.prepare("lower_event",
                "INSERT INTO robot_events (robot_id, \"time\", event, detail) "
                "VALUES ($1, $2, $3, $4) ON CONFLICT DO NOTHING");
}

std::int64_t CommandStore::last_handled_seq() {
  return conn_.exec_prepared("lower_last_seq", db::Params().add(robot_id_)).int64(0, 0);
}

FetchedCommands CommandStore::fetch_after(std::int64_t seq, int limit) {
  db::Params p;
  p.add(robot_id_).add(seq).add(limit);
  db::Result r = conn_.exec_prepared("lower_fetch", p);
  FetchedCommands out;
  if (r.rows() == 0) {
    out.db_now = from_epoch_us(
        conn_.exec("SELECT (extract(epoch FROM clock_timestamp()) * 1000000)::bigint").int64(0, 0));
    return out;
  }
  for (int i = 0; i < r.rows(); ++i) {
    Command c;
    c.robot_id = robot_id_;
    c.seq = r.int64(i, 0);
    c.issued_at = from_epoch_us(r.int64(i, 1));
    c.expires_at = from_epoch_us(r.int64(i, 2));
    c.kind = std::string(r.text(i, 3));
    c.mode_text = std::string(r.text(i, 4));
    c.speed_mps = optional_double(r, i, 5);
    // A missing twist component is not zero: NaN makes the validator reject the row.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    c.twist = {optional_double(r, i, 6).value_or(nan), optional_double(r, i, 7).value_or(nan),
               optional_double(r, i, 8).value_or(nan)};
    c.rule = std::string(r.text(i, 9));
    out.rows.push_back(std::move(c));
  }
  out.db_now = from_epoch_us(r.int64(r.rows() - 1, 10));
  return out;
}

void CommandStore::write_acks(const std::vector<AckRow>& acks) {
  if (acks.empty()) return;
  db::Transaction tx(conn_);
  for (const AckRow& a : acks) {
    db::Params p;
    p.add(robot_id_).add(a.seq).add(to_string(a.status)).add(a.reason);
    p.add(to_timestamptz(a.received_at));
    if (a.executed_at) {
      p.add(to_timestamptz(*a.executed_at));
    } else {
      p.add_null();
    }
    conn_.exec_prepared("lower_ack", p);
  }
  tx.commit();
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
    if (f.target_rpm)
      copy.field(*f.target_rpm);
    else
      copy.null();
    if (f.statusword)
      copy.field(*f.statusword);
    else
      copy.null();
    if (f.fault_code)
      copy.field(*f.fault_code);
    else
      copy.null();
    if (f.fault_text.empty())
      copy.null();
    else
      copy.field(f.fault_text);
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

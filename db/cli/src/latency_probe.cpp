#include "relay/dbcli/latency_probe.hpp"

#include "relay/db/transaction.hpp"

namespace relay::dbcli {

namespace {

constexpr double kProbeSpeedMps = 0.1;

}  // namespace

std::int64_t wall_clock_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t next_free_seq(db::Connection& conn, std::int32_t robot_id) {
  return conn
      .exec("SELECT coalesce(max(seq), 0) + 1 FROM commands WHERE robot_id = $1",
            db::Params().add(robot_id))
      .int64(0, 0);
}

std::int64_t insert_probe_command(db::Connection& conn, std::int32_t robot_id, std::int64_t seq,
                                  int index, std::chrono::milliseconds ttl) {
  db::Transaction tx(conn);
  conn.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode, speed_mps, rule) "
      "VALUES ($1, $2, clock_timestamp() + $3 * interval '1 ms', 'mode', $4, $5, "
      "'latency probe')",
      db::Params()
          .add(robot_id)
          .add(seq)
          .add(static_cast<std::int64_t>(ttl.count()))
          .add(index % 2 == 0 ? "forward" : "backward")
          .add(kProbeSpeedMps));
  tx.commit();
  return wall_clock_us();
}

}  // namespace relay::dbcli

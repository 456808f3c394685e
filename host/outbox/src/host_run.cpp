#include "relay/outbox/host_run.hpp"

#include <stdexcept>

namespace relay::outbox {

namespace {
constexpr const char* kUndefinedFunction = "42883";
}

HostRun start_host_run(db::Connection& conn, std::int32_t robot_id) {
  try {
    db::Result r = conn.exec("SELECT run_id, first_scan_seq FROM start_host_run($1::integer)",
                             db::Params().add(robot_id));
    return {robot_id, r.int64(0, 0), r.int64(0, 1)};
  } catch (const db::DbError& e) {
    if (e.sqlstate() != kUndefinedFunction) throw;
    throw std::runtime_error("the database has no start_host_run (" + std::string(e.what()) +
                             "): run relay-db migrate");
  }
}

void record_progress(db::Connection& conn, const HostRun& run, const HostRunProgress& progress) {
  conn.exec(
      "SELECT host_run_progress($1::integer, $2::bigint, $3::bigint, $4::bigint, $5::bigint, "
      "$6::bigint, $7::boolean)",
      db::Params()
          .add(run.robot_id)
          .add(run.run_id)
          .add(progress.scans_assigned_upto)
          .add(progress.scans_written)
          .add(progress.scans_dropped)
          .add(progress.commands_written)
          .add(progress.stopped ? "true" : "false"));
}

}  // namespace relay::outbox

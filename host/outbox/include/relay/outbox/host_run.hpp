#pragma once

#include <cstdint>

#include "relay/db/connection.hpp"

namespace relay::outbox {

// One run of relay-host as the database records it (host_runs). Scan seqs of the run start at
// first_scan_seq, after every seq an earlier run stored or said it had assigned, so scans a
// killed run lost are never reused and show as missing in host_run_scans. The run id also tags
// every command the run issues, which makes a command batch safe to send again.
struct HostRun {
  std::int32_t robot_id = 0;
  std::int64_t run_id = 0;
  std::int64_t first_scan_seq = 1;
};

// Calls start_host_run(robot_id). A database without it (older than schema 006) is a
// std::runtime_error saying to run relay-db migrate.
HostRun start_host_run(db::Connection& conn, std::int32_t robot_id);

// What a run has done so far, as host_run_progress stores it. The values are totals, not
// increments: a later call corrects an earlier one that was lost with its transaction.
struct HostRunProgress {
  std::int64_t scans_assigned_upto = 0;  // highest scan seq handed out, stored or not
  std::int64_t scans_written = 0;
  std::int64_t scans_dropped = 0;  // assigned and never to be stored: displaced, refused, left
  std::int64_t commands_written = 0;
  bool stopped = false;  // a clean stop: the counters are final
};

// Calls host_run_progress in the caller's transaction, so the counters commit with the rows
// they count.
void record_progress(db::Connection& conn, const HostRun& run, const HostRunProgress& progress);

}  // namespace relay::outbox

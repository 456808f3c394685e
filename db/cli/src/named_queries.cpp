#include "relay/dbcli/named_queries.hpp"

namespace relay::dbcli {

const std::vector<NamedQuery>& named_queries() {
  static const std::vector<NamedQuery> queries = {
      {"nearest-obstacle",
       "nearest valid laser return per second between --from and --to",
       "SELECT second, nearest_mm, step, round(angle_deg::numeric, 2) AS angle_deg, scans "
       "FROM nearest_obstacle_per_second($1::integer, $2::timestamptz, $3::timestamptz)",
       {"robot", "from", "to"}},
      {"scan-at",
       "the scan recorded closest to --at (its ranges: scan-at-ranges)",
       "SELECT scan_seq, host_time, sensor_time_ms, round(offset_ms::numeric, 3) AS offset_ms, "
       "points, nearest_mm FROM scan_closest_to($1::integer, $2::timestamptz)",
       {"robot", "at"}},
      {"scan-at-ranges",
       "the scan recorded closest to --at with all its ranges",
       "SELECT scan_seq, host_time, sensor_time_ms, offset_ms, points, nearest_mm, ranges_mm "
       "FROM scan_closest_to($1::integer, $2::timestamptz)",
       {"robot", "at"}},
      {"scans-per-minute",
       "scans and points recorded per minute",
       "SELECT minute, scans, points, first_scan, last_scan FROM scans_per_minute "
       "WHERE robot_id = $1::integer ORDER BY minute",
       {"robot"}},
      {"command-latency",
       "every command with its ack and how long the robot took to receive and execute it",
       "SELECT seq, kind, mode, rule, issued_at, status, reason, "
       "round(receive_latency_ms::numeric, 3) AS receive_ms, "
       "round(execute_latency_ms::numeric, 3) AS execute_ms "
       "FROM command_latency WHERE robot_id = $1::integer ORDER BY seq",
       {"robot"}},
  };
  return queries;
}

const NamedQuery* find_named_query(const std::string& name) {
  for (const NamedQuery& q : named_queries()) {
    if (q.name == name) return &q;
  }
  return nullptr;
}

}  // namespace relay::dbcli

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
       "scans and points recorded per minute between --from and --to",
       "SELECT minute, scans, points, first_scan, last_scan "
       "FROM scans_per_minute_between($1::integer, $2::timestamptz, $3::timestamptz)",
       {"robot", "from", "to"}},
      {"command-latency",
       "every command issued between --from and --to with its ack and how long the robot took "
       "to receive and execute it",
       "SELECT seq, kind, mode, rule, issued_at, status, reason, "
       // Rounded to microseconds in float8: numeric rounding of every row cost as much as the
       // rest of the query.
       "round(receive_latency_ms * 1000.0) / 1000.0 AS receive_ms, "
       "round(execute_latency_ms * 1000.0) / 1000.0 AS execute_ms "
       "FROM command_latency WHERE robot_id = $1::integer AND issued_at >= $2::timestamptz "
       "AND (issued_at < $3::timestamptz OR $3::timestamptz = 'infinity') ORDER BY seq",
       {"robot", "from", "to"}},
      {"pose-at-obstacle",
       "scans between --from and --to with a return within --within mm, and the robot's pose",
       "SELECT host_time, scan_seq, nearest_mm, "
       "round(nearest_angle_deg::numeric, 2) AS nearest_angle_deg, odometry_time, "
       "round(odometry_age_ms::numeric, 3) AS odometry_age_ms, round(x_m::numeric, 4) AS x_m, "
       "round(y_m::numeric, 4) AS y_m, round(theta_rad::numeric, 4) AS theta_rad, "
       "round(obstacle_x_m::numeric, 4) AS obstacle_x_m, "
       "round(obstacle_y_m::numeric, 4) AS obstacle_y_m "
       "FROM robot_pose_when_obstacle_within($1::integer, $2::timestamptz, $3::timestamptz, "
       "$4::integer)",
       {"robot", "from", "to", "within"}},
      {"commands-around",
       "commands with their acks and robot events within --window ms of --at",
       "SELECT source, \"time\", round(offset_ms::numeric, 3) AS offset_ms, seq, kind, mode, "
       "speed_mps, vx_mps, vy_mps, wz_radps, rule, status, reason, received_at, executed_at, "
       "event, detail FROM commands_around($1::integer, $2::timestamptz, $3::integer)",
       {"robot", "at", "window"}},
      {"closest-per-minute",
       "closest valid laser return per minute between --from and --to",
       "SELECT minute, nearest_mm, host_time, scan_seq, step, "
       "round(angle_deg::numeric, 2) AS angle_deg, scans "
       "FROM closest_approach_per_minute($1::integer, $2::timestamptz, $3::timestamptz)",
       {"robot", "from", "to"}},
      {"scan-xy",
       "the valid returns of the scan closest to --at as x, y in the laser frame",
       "SELECT scan_seq, host_time, step, range_mm, round(angle_rad::numeric, 6) AS angle_rad, "
       "round(x_m::numeric, 4) AS x_m, round(y_m::numeric, 4) AS y_m "
       "FROM scan_points_xy($1::integer, $2::timestamptz)",
       {"robot", "at"}},
      // The pick cell (schema/017).
      {"parts-per-minute",
       "parts the cell's camera saw per minute between --from and --to, and how many were new",
       "SELECT minute, parts_seen, parts_new, observations "
       "FROM parts_seen_per_minute($1::integer, $2::timestamptz, $3::timestamptz)",
       {"cell", "from", "to"}},
      {"belt-speed",
       "the cell's belt speed between --from and --to in buckets of --bucket-s seconds",
       "SELECT bucket, estimates, round(mean_mm_s::numeric, 3) AS mean_mm_s, "
       "round(min_mm_s::numeric, 3) AS min_mm_s, round(max_mm_s::numeric, 3) AS max_mm_s "
       "FROM belt_speed_over_time($1::integer, $2::timestamptz, $3::timestamptz, $4::integer)",
       {"cell", "from", "to", "bucket-s"}},
      {"arm-picks",
       "picks the arm was commanded, attempted, made and missed with pick times between --from "
       "and --to",
       "SELECT arm_id, pick_commands, attempted, picked, missed, "
       "round(success_ratio::numeric, 4) AS success_ratio "
       "FROM arm_picks_between($1::integer, $2::timestamptz, $3::timestamptz)",
       {"arm", "from", "to"}},
      {"arm-commands",
       "every arm command issued between --from and --to with its ack, latencies and how late "
       "the arm was at the pick point",
       "SELECT seq, part_id, gripper, rule, issued_at, at_pick_time, status, reason, "
       "pick_outcome, round(receive_latency_ms * 1000.0) / 1000.0 AS receive_ms, "
       "round(execute_latency_ms * 1000.0) / 1000.0 AS execute_ms, "
       "round(pick_lateness_ms * 1000.0) / 1000.0 AS pick_late_ms "
       "FROM arm_command_latency WHERE arm_id = $1::integer AND issued_at >= $2::timestamptz "
       "AND (issued_at < $3::timestamptz OR $3::timestamptz = 'infinity') ORDER BY seq",
       {"arm", "from", "to"}},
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

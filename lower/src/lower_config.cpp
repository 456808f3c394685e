#include "relay/lower/lower_config.hpp"

#include "relay/cli/cli.hpp"
#include "relay/cli/json_config.hpp"

namespace relay::lower {

LowerConfig load_lower_config(const std::filesystem::path& file) {
  LowerConfig c;
  cli::JsonConfig j = cli::JsonConfig::from_file(file);
  c.robot_id = j.get_int("robot_id", c.robot_id, 0, 2147483647);
  if (j.has("db")) c.db = j.get_string("db", "");
  c.poll_period = std::chrono::milliseconds(
      j.get_int("poll_period_ms", static_cast<int>(c.poll_period.count()), 1, 60000));
  c.notify = j.get_bool("notify", c.notify);
  c.db_timeout = std::chrono::milliseconds(
      j.get_int("db_timeout_ms", static_cast<int>(c.db_timeout.count()), 10, 600000));
  c.feedback_period = std::chrono::milliseconds(
      j.get_int("feedback_period_ms", static_cast<int>(c.feedback_period.count()), 0, 600000));
  c.can = j.get_string("can", c.can);
  std::vector<int> ids(c.node_ids.begin(), c.node_ids.end());
  ids = j.get_int_list("node_ids", ids, 1, 127);
  if (ids.size() != 4) throw cli::UsageError("config key \"node_ids\": expected four node ids");
  c.node_ids.assign(ids.begin(), ids.end());
  c.profile_acceleration_rpm_per_s =
      j.get_double("profile_acceleration_rpm_per_s", c.profile_acceleration_rpm_per_s, 1.0, 1e6);

  c.drive_heartbeat_timeout_ms =
      j.get_int("drive_heartbeat_timeout_ms", c.drive_heartbeat_timeout_ms, 150, 60000);

  cli::JsonConfig limits = j.section("limits");
  c.limits.max_speed_mps = limits.get_double("max_speed_mps", c.limits.max_speed_mps, 0.0, 10.0);
  c.limits.max_wz_radps = limits.get_double("max_wz_radps", c.limits.max_wz_radps, 0.0, 20.0);
  c.limits.clock_skew_allowance = std::chrono::milliseconds(limits.get_int(
      "clock_skew_ms", static_cast<int>(c.limits.clock_skew_allowance.count()), 0, 60000));
  c.limits.max_lifetime = std::chrono::milliseconds(limits.get_int(
      "max_lifetime_ms", static_cast<int>(c.limits.max_lifetime.count()), 1, 3600000));
  limits.finish();

  cli::JsonConfig platform = j.section("platform");
  c.platform.wheel_diameter_m =
      platform.get_double("wheel_diameter_mm", c.platform.wheel_diameter_m * 1000, 1, 2000) / 1000;
  c.platform.wheelbase_m =
      platform.get_double("wheelbase_mm", c.platform.wheelbase_m * 1000, 1, 10000) / 1000;
  c.platform.track_width_m =
      platform.get_double("track_mm", c.platform.track_width_m * 1000, 1, 10000) / 1000;
  c.platform.gear_ratio = platform.get_double("gear_ratio", c.platform.gear_ratio, 0.01, 1000);
  c.platform.max_motor_rpm =
      platform.get_double("max_motor_rpm", c.platform.max_motor_rpm, 1, 100000);
  platform.finish();
  j.finish();
  return c;
}

}  // namespace relay::lower

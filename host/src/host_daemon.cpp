#include "relay/host/host_daemon.hpp"

#include <spdlog/spdlog.h>

#include "relay/time_text.hpp"

namespace relay::host {

HostDaemon::HostDaemon(boost::asio::io_context& io, HostDaemonOptions options,
                       outbox::Outbox& outbox)
    : options_(std::move(options)),
      outbox_(outbox),
      laser_(io, options_.laser),
      policy_(decision::make_avoidance_policy(options_.policy, options_.platform)),
      writer_(outbox, options_.commands),
      scan_seq_(options_.first_scan_seq - 1) {}

void HostDaemon::start() {
  laser_.start_streaming([this](const laser::LaserScan& scan) { on_scan(scan); },
                         [this](const laser::LaserError& error) {
                           ++counters_.laser_errors;
                           spdlog::warn("laser: {}", error.message);
                         });
}

void HostDaemon::stop() {
  laser_.stop();
}

void HostDaemon::on_scan(const laser::LaserScan& scan) {
  ++counters_.scans;
  const TimePoint host_time =
      std::chrono::time_point_cast<std::chrono::microseconds>(scan.host_time);

  decision::RangeScan range{scan.angle_min_rad, scan.angle_increment_rad, scan.ranges_mm, 20,
                            scan.max_range_mm};
  const decision::Decision obstacle = policy_->decide(range);
  ++counters_.decisions;
  if (filter_) {
    const FusedDecision fused = filter_(obstacle);
    writer_.offer(fused.decision, now_us(), fused.text);
  } else {
    writer_.offer(obstacle, now_us());
  }

  // The scan is stored after the command is queued: the command is what the robot waits for.
  outbox::ScanRecord record;
  record.robot_id = options_.robot_id;
  record.scan_seq = ++scan_seq_;
  record.sensor_time_ms = static_cast<std::int32_t>(scan.sensor_timestamp_ms);
  record.host_time = host_time;
  if (scan.sensor_time) {
    record.sensor_time = std::chrono::time_point_cast<std::chrono::microseconds>(*scan.sensor_time);
    record.clock_offset_ms = scan.clock_offset_ms;
    record.clock_drift_ppm = scan.clock_drift_ppm;
  }
  record.start_step = scan.start_step;
  record.end_step = scan.start_step + static_cast<int>(scan.ranges_mm.size()) - 1;
  record.angle_min_rad = scan.angle_min_rad;
  record.angle_step_rad = scan.angle_increment_rad;
  record.ranges_mm.assign(scan.ranges_mm.begin(), scan.ranges_mm.end());
  record.intensities.assign(scan.intensities.begin(), scan.intensities.end());
  outbox_.push(std::move(record));
}

}  // namespace relay::host

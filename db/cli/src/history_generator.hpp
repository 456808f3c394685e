#pragma once

// Synthetic sensor history for `relay-db bench history`: what one robot records, row for row as
// the history tables after migration 010 hold it. Everything is a pure function of the robot,
// the seed and the time, so any window can be generated on its own (chunks, connections and the
// three load methods all see exactly the same rows).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "relay/command.hpp"
#include "relay/scan_summary.hpp"

namespace relay::dbcli::history {

// The Hokuyo UST-10LX as the relay records it.
inline constexpr double kScanHz = 40.0;
inline constexpr std::int32_t kStartStep = 0;
inline constexpr std::int32_t kEndStep = 1080;
inline constexpr std::int32_t kBeams = kEndStep - kStartStep + 1;
inline constexpr double kAngleMinRad = -2.356194490192345;
inline constexpr double kAngleStepRad = 0.004363323129985824;
inline constexpr double kOdometryHz = 20.0;
inline constexpr double kMotorHz = 20.0;
inline constexpr double kDetectionHz = 10.0;
inline constexpr double kCommandHz = 10.0;

struct ScanRow {
  std::int32_t robot_id = 0;
  std::int64_t scan_seq = 0;
  TimePoint host_time{};
  std::int32_t sensor_time_ms = 0;
  ScanSummary summary;
  std::vector<std::uint8_t> ranges_packed;
};

struct OdometryRow {
  std::int32_t robot_id = 0;
  TimePoint time{};
  double x_m = 0, y_m = 0, theta_rad = 0, vx_mps = 0, vy_mps = 0, wz_radps = 0;
};

// fault_code/fault_text are NULL when has_fault is false.
struct MotorRow {
  std::int32_t robot_id = 0;
  TimePoint time{};
  std::int16_t wheel = 1;
  double velocity_rpm = 0, target_rpm = 0;
  std::int32_t statusword = 0;
  bool has_fault = false;
  std::int32_t fault_code = 0;
  std::string fault_text;
};

// corners and inliers are NULL when absent.
struct DetectionRow {
  std::int32_t robot_id = 0;
  std::int64_t frame_seq = 0;
  std::string kind;
  std::int32_t idx = 0;
  TimePoint time{};
  std::int32_t box_x = 0, box_y = 0, box_w = 0, box_h = 0;
  std::optional<std::vector<double>> corners;
  double score = 0;
  std::optional<std::int32_t> inliers;
};

struct EventRow {
  std::int32_t robot_id = 0;
  TimePoint time{};
  std::string event;
  std::string detail;
};

// A twist command as issue_command stores one (kind 'twist', mode and speed NULL).
struct CommandRow {
  std::int32_t robot_id = 0;
  std::int64_t seq = 0;
  TimePoint issued_at{};
  TimePoint expires_at{};
  double vx_mps = 0, vy_mps = 0, wz_radps = 0;
  std::string rule;
};

// executed_at is NULL for a rejected command.
struct AckRow {
  std::int32_t robot_id = 0;
  std::int64_t seq = 0;
  std::string status;
  std::string reason;
  TimePoint received_at{};
  std::optional<TimePoint> executed_at;
};

// Everything one robot recorded in one window of time.
struct HistoryChunk {
  std::vector<ScanRow> scans;
  std::vector<OdometryRow> odometry;
  std::vector<MotorRow> motor;
  std::vector<DetectionRow> detections;
  std::vector<EventRow> events;
  std::vector<CommandRow> commands;
  std::vector<AckRow> acks;

  void clear();
  std::size_t rows() const;
};

// One robot in a room of its own: walls with a doorway, pillars, and people walking about; the
// robot drives a smooth closed path through it. The laser sees the room with the sensor's noise
// and a few no-echo beams; the wheels, camera and host follow the same motion.
class RobotHistory {
 public:
  RobotHistory(std::int32_t robot_id, TimePoint start, std::uint64_t seed);

  // Appends every row whose nominal time is in [from_us, to_us) microseconds after start.
  // Commands and acks are made only when `with_commands`.
  void generate(std::int64_t from_us, std::int64_t to_us, bool with_commands,
                HistoryChunk& out) const;

  // The ranges of scan `index` (0 = the first scan at start), for the size samples.
  void scan_ranges(std::int64_t index, std::vector<std::int32_t>& ranges_mm) const;

  std::int32_t robot_id() const { return robot_id_; }

  struct Circle {
    double x0_m, y0_m, radius_m;
    double ax_m, ay_m, wx_radps, wy_radps, phase_rad;  // Lissajous motion (0: static)
  };

 private:
  struct Pose {
    double x_m, y_m, theta_rad, speed_mps, wz_radps;
  };
  Pose pose_at(double t_s) const;
  // Drive faults: one in every half hour, cleared 2 s later. Returns the fault's start in
  // microseconds after start when `t_us` is inside one, else -1.
  std::int64_t fault_at(std::int64_t t_us) const;
  std::int64_t fault_start_us(std::int64_t k) const;
  void cast(double t_s, std::uint64_t noise_seed, std::vector<std::int32_t>& ranges_mm) const;

  std::int32_t robot_id_;
  TimePoint start_;
  std::uint64_t seed_;
  double width_m_, depth_m_;
  double door_from_m_, door_to_m_;  // doorway in the far wall (y = depth)
  double path_ax_m_, path_ay_m_, path_wx_, path_wy_, path_phase_;
  std::vector<Circle> circles_;  // pillars (static) first, then people
  std::int32_t sensor_offset_ms_;
};

// How many rows of a stream with period `period_us` fall in [0, duration_us).
std::int64_t rows_in(std::int64_t duration_us, std::int64_t period_us);

// The second generator for the size comparison: a smooth outline (a few sinusoids over the
// angle, slowly changing) plus Gaussian noise, no objects and no dropouts.
void smooth_noise_ranges(std::int64_t index, std::uint64_t seed,
                         std::vector<std::int32_t>& ranges_mm);

// Scans from the project's laser simulator (sim/world's ray caster over the corridor scenario,
// the robot turning slowly): `count` scans, 40 per simulated second. Empty when the scenario
// file is not found (an installed build without the source tree).
std::vector<std::vector<std::int32_t>> simulator_scans(int count);

// Builds the stored row of a scan: summary and packed ranges as the writer computes them.
ScanRow make_scan_row(std::int32_t robot_id, std::int64_t scan_seq, TimePoint host_time,
                      const std::vector<std::int32_t>& ranges_mm);

}  // namespace relay::dbcli::history

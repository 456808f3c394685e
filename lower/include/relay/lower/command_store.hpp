#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/shared/command.hpp"

namespace relay::lower {

struct AckRow {
  std::int64_t seq = 0;
  AckStatus status = AckStatus::kRejected;
  std::string reason;
  TimePoint received_at{};
  std::optional<TimePoint> executed_at;
};

struct FeedbackRow {
  TimePoint time{};
  int wheel = 1;  // 1..4, motor order of the Mecanum table
  double velocity_rpm = 0.0;
  std::optional<double> target_rpm;
  std::optional<int> statusword;
  std::optional<int> fault_code;
  std::string fault_text;
};

struct OdometryRow {
  TimePoint time{};
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
  Twist twist;
};

// One line of the robot's own history (robot_events): event is one of the kinds the schema
// lists (started, stopped, lease_expired, database_lost, database_back, drive_fault,
// fault_reset).
struct EventRow {
  TimePoint time{};
  std::string event;
  std::string detail;
};

struct FetchedCommands {
  std::vector<Command> rows;  // ascending seq
  TimePoint db_now{};         // the database's clock when it answered
};

// The robot's side of the command tables, as the robot executor role sees them.
class CommandStore {
 public:
  CommandStore(db::Connection& conn, std::int32_t robot_id);

  // The highest seq this robot has acked: derived from command_acks, so it survives restarts
  // without state of its own and old commands never replay.
  std::int64_t last_handled_seq();
  FetchedCommands fetch_after(std::int64_t seq, int limit = 64);
  // Idempotent: an ack already stored (a retry after a lost reply) is not written twice.
  void write_acks(const std::vector<AckRow>& acks);
  // Idempotent too: rows already stored are skipped (db::StagedCopy), the rest are written.
  void write_feedback(const std::vector<FeedbackRow>& rows);
  void write_odometry(const std::vector<OdometryRow>& rows);
  // Idempotent like write_acks().
  void write_events(const std::vector<EventRow>& events);

 private:
  void prepare();
  void ensure_staging();

  db::Connection& conn_;
  std::int32_t robot_id_;
  bool staging_ready_ = false;
};

}  // namespace relay::lower

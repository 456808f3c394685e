#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/lower/ack_item.hpp"
#include "relay/lower/fetched_row.hpp"
#include "relay/lower/seq_ranges.hpp"
#include "relay/command.hpp"

namespace relay::lower {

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
  std::vector<FetchedRow> rows;  // newest first
  TimePoint db_now{};            // the database's clock when it answered
};

// Rows the ack statements stored (a repeat stores nothing: ON CONFLICT DO NOTHING).
struct AckCounts {
  std::int64_t acks = 0;        // individual acks handed to the server
  std::int64_t superseded = 0;  // rows a SupersededRange acked
  std::int64_t late = 0;        // rows a LateRowSweep acked
};

// The robot's side of the command tables, as the robot executor role sees them.
class CommandStore {
 public:
  CommandStore(db::Connection& conn, std::int32_t robot_id);

  // The highest seq this robot has acked: derived from command_acks, so it survives restarts
  // without state of its own and old commands never replay.
  std::int64_t last_handled_seq();
  // At most `limit` rows above `after` outside `handled`, newest first (db::kFetchCommandsSql).
  // No row's contents can make this throw; a row that does not convert comes back unreadable.
  FetchedCommands fetch(std::int64_t after, const SeqRanges& handled, int limit = 64);

  // In one transaction, in order. Idempotent: an ack already stored (a retry after a lost
  // reply) is not written twice.
  AckCounts write_acks(const std::vector<AckItem>& items);
  // One item in a transaction of its own. With `refused` set (the server refused its times),
  // its times are the database's clock and the refusal is appended to its reason.
  AckCounts write_ack(const AckItem& item, const std::optional<std::string>& refused);

  // Idempotent too: rows already stored are skipped (db::StagedCopy), the rest are written.
  void write_feedback(const std::vector<FeedbackRow>& rows);
  void write_odometry(const std::vector<OdometryRow>& rows);
  // Idempotent like write_acks().
  void write_events(const std::vector<EventRow>& events);

 private:
  void prepare();
  void ensure_staging();
  AckCounts write_ack_rows(const std::vector<const AckRow*>& rows);
  AckCounts write_item(const AckItem& item, const std::optional<std::string>& refused);

  db::Connection& conn_;
  std::int32_t robot_id_;
  bool staging_ready_ = false;
};

}  // namespace relay::lower

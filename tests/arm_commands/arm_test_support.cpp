#include "arm_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

#include "arm_sql.hpp"
#include "relay/db/error.hpp"
#include "relay/db/result.hpp"

namespace relay::arm_test {

std::string expect_sqlstate(db::Connection& conn, const std::string& sql, const db::Params& params,
                            const std::string& state) {
  try {
    conn.exec(sql, params);
    ADD_FAILURE() << "accepted: " << sql;
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), state) << sql << ": " << e.what();
    if (e.sqlstate() == state) return e.what();
  }
  return {};
}

TimePoint database_now(db::Connection& conn) {
  return TimePoint(microseconds(
      conn.exec("SELECT (extract(epoch FROM clock_timestamp()) * 1000000)::bigint").int64(0, 0)));
}

std::int64_t us_of(TimePoint t) {
  return t.time_since_epoch().count();
}

signing::ArmCommand pick_command(db::Connection& clock, std::int32_t arm_id, std::int64_t part_id,
                                 milliseconds lead, milliseconds lease) {
  signing::ArmCommand c;
  c.arm_id = arm_id;
  c.issued_at = database_now(clock);
  c.expires_at = c.issued_at + lease;
  c.at_pick_time = c.issued_at + lead;
  c.base_deg = 86.79;
  c.shoulder_deg = 41.70;
  c.elbow_deg = 32.01;
  c.gripper = std::string(signing::kGripperClosed);
  c.part_id = part_id;
  c.rule = "pick_on_belt";
  return c;
}

db::Params issue_params(const signing::ArmCommand& c, std::optional<std::int64_t> host_run,
                        std::optional<std::int64_t> host_ref) {
  db::Params p;
  p.add(c.arm_id);
  if (c.seq == 0) {
    p.add_null();
  } else {
    p.add(c.seq);
  }
  p.add(us_of(c.issued_at)).add(us_of(c.expires_at));
  p.add(c.base_deg).add(c.shoulder_deg).add(c.elbow_deg).add(c.gripper);
  p.add(us_of(c.at_pick_time)).add(c.part_id).add(c.rule);
  if (c.key_id.empty()) {
    p.add_null().add_null();
  } else {
    std::string hex = "\\x";
    for (std::uint8_t b : c.signature) {
      char two[3];
      std::snprintf(two, sizeof two, "%02x", b);
      hex += two;
    }
    p.add(c.key_id).add(hex);
  }
  p.add(host_run).add(host_ref);
  return p;
}

std::int64_t issue(db::Connection& conn, const signing::ArmCommand& command,
                   std::optional<std::int64_t> host_run, std::optional<std::int64_t> host_ref) {
  return conn.exec(arm_sql::kIssueArmCommandSql, issue_params(command, host_run, host_ref))
      .int64(0, 0);
}

signing::ArmCommand fetched_command(const db::Result& r, int row, std::int32_t arm_id) {
  signing::ArmCommand c;
  c.arm_id = arm_id;
  c.seq = r.int64(row, 0);
  c.issued_at = TimePoint(microseconds(r.int64(row, 1)));
  c.expires_at = TimePoint(microseconds(r.int64(row, 2)));
  c.base_deg = r.float64(row, 3);
  c.shoulder_deg = r.float64(row, 4);
  c.elbow_deg = r.float64(row, 5);
  c.gripper = std::string(r.text(row, 6));
  c.at_pick_time = TimePoint(microseconds(r.int64(row, 7)));
  if (!r.is_null(row, 8)) c.part_id = r.int64(row, 8);
  c.rule = std::string(r.text(row, 9));
  c.key_id = std::string(r.text(row, 10));
  const std::string_view hex = r.text(row, 11);
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    c.signature.push_back(
        static_cast<std::uint8_t>(std::stoi(std::string(hex.substr(i, 2)), nullptr, 16)));
  }
  return c;
}

std::optional<db::Notification> wait_for_notification(db::Connection& conn, milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  for (;;) {
    if (std::optional<db::Notification> n = conn.next_notification()) return n;
    if (std::chrono::steady_clock::now() >= end) return std::nullopt;
    std::this_thread::sleep_for(milliseconds(5));
  }
}

}  // namespace relay::arm_test

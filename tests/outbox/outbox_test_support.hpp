#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "relay/db/connection.hpp"
#include "relay/outbox/outbox.hpp"
#include "relay/outbox/records.hpp"
#include "relay/time_text.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay::outbox::test {

inline ScanRecord scan(std::int64_t seq, int points = 1081, std::int32_t robot = 1) {
  ScanRecord s;
  s.robot_id = robot;
  s.scan_seq = seq;
  s.sensor_time_ms = static_cast<std::int32_t>(seq * 25);
  s.host_time = now_us();
  s.start_step = 0;
  s.end_step = points - 1;
  s.angle_min_rad = -2.356;
  s.angle_step_rad = 0.00436;
  for (int i = 0; i < points; ++i) s.ranges_mm.push_back(1000 + i);
  return s;
}

// A mode command; its seq is the database's to assign.
inline CommandRecord command(const std::string& rule = "test", std::int32_t robot = 1,
                             const std::string& mode = "forward") {
  CommandRecord r;
  r.command.robot_id = robot;
  r.command.issued_at = now_us();
  r.command.expires_at = r.command.issued_at + std::chrono::milliseconds(300);
  r.command.kind = "mode";
  r.command.mode_text = mode;
  r.command.speed_mps = mode == "stop" ? 0.0 : 0.2;
  r.command.rule = rule;
  return r;
}

inline bool wait_for(const std::function<bool()>& done,
                     std::chrono::seconds limit = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// `table` is always a fixed name from the test.
inline std::int64_t count(db::Connection& conn, const std::string& table) {
  return conn.exec("SELECT count(*) FROM " + table).int64(0, 0);
}

// What most outbox tests start from: a migrated database of their own, a host login provisioned
// the way the product does (the outbox writes as it) and the owner's connection for checking.
class OutboxDatabase : public ::testing::Test {
 protected:
  OutboxOptions writer_options() const {
    OutboxOptions options;
    options.dsn = writer.dsn();
    return options;
  }

  relay::testing::TestDatabase database;
  relay::testing::TestLogin writer{database, "host"};
  db::Connection owner = database.connect();
};

}  // namespace relay::outbox::test

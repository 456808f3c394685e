#include "relay/outbox/outbox.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "relay/db/migrator.hpp"
#include "relay/shared/time_text.hpp"
#include "test_database.hpp"

namespace relay::outbox {
namespace {

ScanRecord scan(std::int64_t seq, int points = 1081) {
  ScanRecord s;
  s.robot_id = 1;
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

CommandRecord command(std::int64_t seq) {
  CommandRecord r;
  r.command.robot_id = 1;
  r.command.seq = seq;
  r.command.issued_at = now_us();
  r.command.expires_at = r.command.issued_at + std::chrono::milliseconds(300);
  r.command.kind = "mode";
  r.command.mode_text = "forward";
  r.command.speed_mps = 0.2;
  r.command.rule = "test";
  return r;
}

bool wait_for(const std::function<bool()>& done,
              std::chrono::seconds limit = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

std::int64_t count(db::Connection& conn, const std::string& table) {
  return conn.exec("SELECT count(*) FROM " + table).int64(0, 0);
}

TEST(Outbox, WritesCommandsScansPaperPointsAndDetections) {
  testing::TestDatabase database;
  OutboxOptions options;
  options.dsn = database.dsn();
  options.paper_points = true;
  Outbox outbox(options);
  outbox.start();
  for (int i = 1; i <= 5; ++i) outbox.push(scan(i));
  outbox.push(command(1));
  outbox.push(command(2));
  DetectionRecord d;
  d.robot_id = 1;
  d.frame_seq = 9;
  d.kind = "target";
  d.time = now_us();
  d.box = {{10, 20, 30, 40}};
  d.corners = {1, 2, 3, 4, 5, 6, 7, 8.5};
  d.score = 0.9;
  d.inliers = 42;
  outbox.push(d);
  outbox.stop();
  db::Connection conn = database.connect();
  EXPECT_EQ(count(conn, "laser_scans"), 5);
  EXPECT_EQ(count(conn, "laser_points"), 5 * 1081);
  EXPECT_EQ(count(conn, "commands"), 2);
  EXPECT_EQ(conn.exec("SELECT corners[8], inliers, box_w FROM detections").float64(0, 0), 8.5);
  EXPECT_EQ(
      conn.exec("SELECT data FROM laser_points WHERE scan_seq = 3 AND step = 1080").int64(0, 0),
      2080);
  const OutboxCounters c = outbox.counters();
  EXPECT_EQ(c.scans_written, 5);
  EXPECT_EQ(c.points_written, 5 * 1081);
  EXPECT_EQ(c.commands_written, 2);
  EXPECT_EQ(c.detections_written, 1);
  EXPECT_EQ(c.queued, 0u);
}

TEST(Outbox, RowsAlreadyStoredAreSkippedNotDuplicated) {
  testing::TestDatabase database;
  OutboxOptions options;
  options.dsn = database.dsn();
  {
    Outbox first(options);
    first.start();
    first.push(scan(1));
    first.push(command(1));
    first.stop();
  }
  Outbox again(options);
  again.start();
  again.push(scan(1));  // as a retry after a lost commit reply would
  again.push(command(1));
  again.push(scan(2));
  again.stop();
  db::Connection conn = database.connect();
  EXPECT_EQ(count(conn, "laser_scans"), 2);
  EXPECT_EQ(count(conn, "commands"), 1);
  EXPECT_EQ(again.counters().duplicates_skipped, 2);
}

TEST(Outbox, ARowTheServerRefusesIsCountedAndDoesNotBlockTheRest) {
  testing::TestDatabase database;
  OutboxOptions options;
  options.dsn = database.dsn();
  options.flush_period = std::chrono::milliseconds(20);
  Outbox outbox(options);
  outbox.start();
  ScanRecord bad = scan(1);
  bad.end_step = 5;  // violates the ranges/step-range check
  outbox.push(bad);
  ASSERT_TRUE(wait_for([&] { return outbox.counters().rejected_rows == 1; }));
  outbox.push(scan(2));
  outbox.stop();
  db::Connection conn = database.connect();
  EXPECT_EQ(count(conn, "laser_scans"), 1);
}

TEST(Outbox, MemoryIsBoundedWhileTheDatabaseIsAway) {
  OutboxOptions options;
  options.dsn = "host=127.0.0.1 port=1 connect_timeout=1";
  options.max_sensor_rows = 10;
  Outbox outbox(options);
  outbox.start();
  int displaced = 0;
  for (int i = 1; i <= 25; ++i) displaced += outbox.push(scan(i, 10)) ? 0 : 1;
  const OutboxCounters c = outbox.counters();
  EXPECT_EQ(displaced, 15);
  EXPECT_EQ(c.dropped_scans, 15);
  EXPECT_EQ(c.queued, 10u);
  EXPECT_FALSE(outbox.connected());
  outbox.stop(std::chrono::milliseconds(0));
}

TEST(Outbox, KeepsEveryRowAcrossAServerRestartAndWritesNoneTwice) {
  testing::PrivateCluster cluster;
  {
    db::Connection c(cluster.dsn());
    db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(c);
  }
  OutboxOptions options;
  options.dsn = cluster.dsn();
  options.flush_period = std::chrono::milliseconds(20);
  Outbox outbox(options);
  outbox.start();
  std::int64_t seq = 0;
  auto push_some = [&](int n) {
    for (int i = 0; i < n; ++i) {
      outbox.push(scan(++seq, 200));
      if (seq % 10 == 0) outbox.push(command(seq / 10));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  };
  push_some(100);
  ASSERT_TRUE(wait_for([&] { return outbox.counters().scans_written == 100; }));
  ASSERT_EQ(cluster.run("stop"), 0);
  push_some(100);  // written while the server is down: they wait in the outbox
  EXPECT_GT(outbox.counters().queued, 0u);
  ASSERT_EQ(cluster.run("start"), 0);
  push_some(100);
  ASSERT_TRUE(wait_for([&] { return outbox.counters().queued == 0; }));
  outbox.stop();
  db::Connection conn(cluster.dsn());
  EXPECT_EQ(count(conn, "laser_scans"), 300);
  EXPECT_EQ(
      conn.exec("SELECT count(DISTINCT scan_seq), min(scan_seq), max(scan_seq) FROM laser_scans")
          .int64(0, 0),
      300);
  EXPECT_EQ(count(conn, "commands"), 30);
  const OutboxCounters c = outbox.counters();
  EXPECT_EQ(c.scans_written, 300);
  EXPECT_EQ(c.dropped_scans, 0);
  EXPECT_GE(c.connection_failures, 1);
}

}  // namespace
}  // namespace relay::outbox

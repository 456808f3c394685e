#include <gtest/gtest.h>

#include "test_database.hpp"

namespace relay {
namespace {

void expect_sqlstate(db::Connection& conn, const std::string& sql, const std::string& state) {
  try {
    conn.exec(sql);
    ADD_FAILURE() << "accepted: " << sql;
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), state) << sql << ": " << e.what();
  }
}

TEST(Schema, CommandSeqMustIncreasePerRobot) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  const std::string insert =
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) VALUES ($1, $2, "
      "now() + interval '1 s', 'mode', 'stop')";
  conn.exec(insert, db::Params().add(1).add(std::int64_t{5}));
  conn.exec(insert, db::Params().add(2).add(std::int64_t{1}));  // other robots count on their own
  expect_sqlstate(conn,
                  "INSERT INTO commands (robot_id, seq, expires_at, kind) VALUES (1, 5, now() + "
                  "interval '1 s', 'mode')",
                  "23505");
  expect_sqlstate(conn,
                  "INSERT INTO commands (robot_id, seq, expires_at, kind) VALUES (1, 3, now() + "
                  "interval '1 s', 'mode')",
                  "23505");
  expect_sqlstate(conn,
                  "INSERT INTO commands (robot_id, seq, expires_at, kind) VALUES (3, 0, now() + "
                  "interval '1 s', 'mode')",
                  "23514");
  conn.exec(insert, db::Params().add(1).add(std::int64_t{6}));
}

TEST(Schema, EachCommandGetsExactlyOneAckWithAKnownStatus) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind) VALUES (1, 1, now() + interval '1 "
      "s', 'mode')");
  conn.exec("INSERT INTO command_acks VALUES (1, 1, 'executed', '', now(), now())");
  expect_sqlstate(conn, "INSERT INTO command_acks VALUES (1, 1, 'rejected', 'again', now(), NULL)",
                  "23505");
  expect_sqlstate(conn, "INSERT INTO command_acks VALUES (1, 2, 'executed', '', now(), now())",
                  "23503");
  conn.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind) VALUES (1, 2, now() + interval '1 "
      "s', 'mode')");
  expect_sqlstate(conn, "INSERT INTO command_acks VALUES (1, 2, 'lost', '', now(), now())",
                  "23514");
}

TEST(Schema, ScanArraysMustMatchTheirStepRange) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  expect_sqlstate(conn,
                  "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, "
                  "start_step, end_step, ranges_mm) VALUES (1, 1, 0, now(), 0, 3, '{1,2}')",
                  "23514");
}

TEST(HistoryQueries, NearestObstaclePerSecondAndScanClosestTo) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  // Three scans: two in one second, one in the next. Values below 20 mm are error codes.
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES "
      "(1, 1, 0, '2026-05-01 10:00:00.100+00', 0, 4, '{900, 3, 800, 1200, 700}'), "
      "(1, 2, 25, '2026-05-01 10:00:00.600+00', 0, 4, '{950, 650, 2000, 2000, 2000}'), "
      "(1, 3, 50, '2026-05-01 10:00:01.100+00', 0, 4, '{1, 1, 1500, 1, 1}'), "
      "(2, 1, 0, '2026-05-01 10:00:00.200+00', 0, 4, '{100, 100, 100, 100, 100}')");
  db::Result r = conn.exec(
      "SELECT nearest_mm, step, scans FROM nearest_obstacle_per_second(1, "
      "'2026-05-01 10:00:00+00', '2026-05-01 10:00:02+00')");
  ASSERT_EQ(r.rows(), 2);
  EXPECT_EQ(r.int64(0, 0), 650);
  EXPECT_EQ(r.int64(0, 1), 1);
  EXPECT_EQ(r.int64(0, 2), 2);
  EXPECT_EQ(r.int64(1, 0), 1500);
  EXPECT_EQ(r.int64(1, 1), 2);

  db::Result closest = conn.exec(
      "SELECT scan_seq, nearest_mm FROM scan_closest_to(1, '2026-05-01 10:00:00.900+00')");
  ASSERT_EQ(closest.rows(), 1);
  EXPECT_EQ(closest.int64(0, 0), 3);  // 200 ms after beats 300 ms before
  EXPECT_EQ(closest.int64(0, 1), 1500);

  db::Result per_minute =
      conn.exec("SELECT scans, points FROM scans_per_minute WHERE robot_id = 1");
  ASSERT_EQ(per_minute.rows(), 1);
  EXPECT_EQ(per_minute.int64(0, 0), 3);
  EXPECT_EQ(per_minute.int64(0, 1), 15);
}

TEST(HistoryQueries, CommandLatencyJoinsAcks) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  // Acks must be timed near the database clock, so the history is a minute old, not a date.
  const std::string t0(
      conn.exec("SELECT date_trunc('second', now() - interval '1 minute')::text").text(0, 0));
  conn.exec(
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode) VALUES "
      "(1, 1, $1::timestamptz, $1::timestamptz + interval '1 s', 'mode', 'forward'), "
      "(1, 2, $1::timestamptz + interval '0.5 s', $1::timestamptz + interval '1 s', 'mode', "
      "'stop')",
      db::Params().add(t0));
  conn.exec(
      "INSERT INTO command_acks VALUES (1, 1, 'executed', '', $1::timestamptz + interval '4 ms', "
      "$1::timestamptz + interval '6 ms')",
      db::Params().add(t0));
  db::Result r = conn.exec(
      "SELECT seq, status, receive_latency_ms, execute_latency_ms FROM command_latency "
      "ORDER BY seq");
  ASSERT_EQ(r.rows(), 2);
  EXPECT_EQ(r.text(0, 1), "executed");
  EXPECT_NEAR(r.float64(0, 2), 4.0, 1e-6);
  EXPECT_NEAR(r.float64(0, 3), 6.0, 1e-6);
  EXPECT_TRUE(r.is_null(1, 1));  // not acked yet
}

}  // namespace
}  // namespace relay

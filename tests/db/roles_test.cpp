#include <gtest/gtest.h>

#include "test_database.hpp"

namespace relay {
namespace {

// Login roles that are members of the product's group roles; roles are cluster-wide, so each
// run uses names of its own and drops them afterwards.
class RolesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string s = relay::testing::unique_suffix();
    host_ = "host_" + s;
    robot7_ = "robot7_" + s;
    analyst_ = "analyst_" + s;
    db::Connection admin = database_.connect();
    admin.exec("CREATE ROLE " + host_ + " LOGIN IN ROLE relay_writer");
    admin.exec("CREATE ROLE " + robot7_ + " LOGIN IN ROLE relay_executor");
    admin.exec("CREATE ROLE " + analyst_ + " LOGIN IN ROLE relay_analyst");
    admin.exec("INSERT INTO robot_logins (role_name, robot_id) VALUES ($1, 7)",
               db::Params().add(robot7_));
    admin.exec(
        "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) VALUES "
        "(7, 1, now() + interval '1 min', 'mode', 'forward'), "
        "(8, 1, now() + interval '1 min', 'mode', 'back')");
  }
  void TearDown() override {
    db::Connection admin = database_.connect();
    for (const std::string& r : {host_, robot7_, analyst_}) {
      admin.exec("DROP OWNED BY " + r);
      admin.exec("DROP ROLE " + r);
    }
  }
  db::Connection as(const std::string& role) {
    return db::Connection(database_.dsn() + " user=" + role);
  }
  static void expect_refused(db::Connection& conn, const std::string& sql) {
    try {
      conn.exec(sql);
      ADD_FAILURE() << "allowed: " << sql;
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), "42501") << sql << ": " << e.what();
    }
  }

  relay::testing::TestDatabase database_;
  std::string host_, robot7_, analyst_;
};

TEST_F(RolesTest, HostWriterIssuesCommandsAndSensorRowsButNeverAcks) {
  db::Connection host = as(host_);
  host.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) "
      "VALUES (7, 2, now() + interval '1 s', 'mode', 'stop')");
  host.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES (7, 1, 0, now(), 0, 1, '{1000,1001}')");
  EXPECT_EQ(host.exec("SELECT count(*) FROM commands").int64(0, 0), 3);
  expect_refused(host, "INSERT INTO command_acks VALUES (7, 1, 'executed', '', now(), now())");
  expect_refused(host, "DELETE FROM commands");
  expect_refused(host, "UPDATE commands SET mode = 'back'");
  expect_refused(host, "DROP TABLE commands");
}

TEST_F(RolesTest, RobotExecutorSeesAndAcksOnlyItsOwnCommands) {
  db::Connection robot = as(robot7_);
  db::Result visible = robot.exec("SELECT robot_id FROM commands");
  ASSERT_EQ(visible.rows(), 1);
  EXPECT_EQ(visible.int64(0, 0), 7);
  robot.exec("INSERT INTO command_acks VALUES (7, 1, 'executed', '', now(), now())");
  robot.exec(
      "INSERT INTO motor_feedback (robot_id, \"time\", wheel, velocity_rpm) "
      "VALUES (7, now(), 1, 100)");
  expect_refused(robot, "INSERT INTO command_acks VALUES (8, 1, 'executed', '', now(), now())");
  expect_refused(robot,
                 "INSERT INTO motor_feedback (robot_id, \"time\", wheel, velocity_rpm) "
                 "VALUES (8, now(), 1, 100)");
  expect_refused(robot,
                 "INSERT INTO commands (robot_id, seq, expires_at, kind) "
                 "VALUES (7, 5, now(), 'mode')");
  expect_refused(robot,
                 "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, "
                 "ranges_mm) VALUES (7, 1, 0, now(), '{}')");
  expect_refused(robot, "UPDATE command_acks SET status = 'rejected'");
  robot.exec("INSERT INTO odometry VALUES (7, now(), 0.1, 0, 0, 0.2, 0, 0)");
  expect_refused(robot, "INSERT INTO odometry VALUES (8, now(), 0.1, 0, 0, 0.2, 0, 0)");
  EXPECT_EQ(robot.exec("SELECT count(*) FROM odometry").int64(0, 0), 1);
  robot.exec("INSERT INTO robot_events VALUES (7, now(), 'lease_expired', 'seq 1')");
  expect_refused(robot, "INSERT INTO robot_events VALUES (8, now(), 'lease_expired', 'seq 1')");
  try {
    robot.exec("INSERT INTO robot_events VALUES (7, now(), 'exploded', '')");
    ADD_FAILURE() << "an unknown event kind was stored";
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), "23514") << e.what();  // check_violation
  }
}

TEST_F(RolesTest, AnalystReadsEverythingAndWritesNothing) {
  db::Connection analyst = as(analyst_);
  EXPECT_EQ(analyst.exec("SELECT count(*) FROM commands").int64(0, 0), 2);
  EXPECT_EQ(analyst.exec("SELECT count(*) FROM command_latency").int64(0, 0), 2);
  analyst.exec("SELECT * FROM nearest_obstacle_per_second(7, '-infinity', 'infinity')");
  expect_refused(analyst,
                 "INSERT INTO commands (robot_id, seq, expires_at, kind) "
                 "VALUES (7, 9, now(), 'mode')");
  expect_refused(analyst, "INSERT INTO laser_points VALUES (1, 1, 1, 1, 1, 't')");
  expect_refused(analyst, "DELETE FROM laser_scans");
  analyst.exec("SELECT count(*) FROM odometry");
  expect_refused(analyst, "INSERT INTO odometry VALUES (7, now(), 0, 0, 0, 0, 0, 0)");
}

}  // namespace
}  // namespace relay

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

// Login roles provisioned in the product's group roles (relay_provision_login): what each kind
// of login may and may not do.
class RolesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db::Connection owner = database_.connect();
    owner.exec(
        "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) VALUES "
        "(7, 1, now() + interval '1 min', 'mode', 'forward'), "
        "(8, 1, now() + interval '1 min', 'mode', 'back')");
  }
  static void expect_sqlstate(db::Connection& conn, const std::string& sql,
                              const std::string& state) {
    try {
      conn.exec(sql);
      ADD_FAILURE() << "allowed: " << sql;
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), state) << sql << ": " << e.what();
    }
  }
  static void expect_refused(db::Connection& conn, const std::string& sql) {
    expect_sqlstate(conn, sql, "42501");  // insufficient_privilege
  }

  relay::testing::TestDatabase database_;
  relay::testing::TestLogin host_{database_, "host"};
  relay::testing::TestLogin robot7_{database_, "robot", 7};
  relay::testing::TestLogin analyst_{database_, "analyst"};
  relay::testing::TestLogin operator_{database_, "operator"};
};

constexpr const char* kIssueForward =
    "SELECT issue_command(7, NULL, now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, "
    "NULL, NULL, 'test', NULL, NULL)";

TEST_F(RolesTest, HostWriterIssuesCommandsThroughIssueCommandOnlyAndNeverAcks) {
  db::Connection host = host_.connect();
  expect_refused(host,
                 "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) "
                 "VALUES (7, 2, now() + interval '1 s', 'mode', 'stop')");
  EXPECT_EQ(host.exec(kIssueForward).int64(0, 0), 2);
  // A reserved block, issued in one transaction.
  host.exec("BEGIN");
  const std::int64_t first = host.exec("SELECT reserve_command_seq(7, 2)").int64(0, 0);
  EXPECT_EQ(first, 3);
  for (std::int64_t seq : {first, first + 1}) {
    host.exec(
        "SELECT issue_command(7, $1, now(), now() + interval '1 s', 'mode', 'stop', 0, NULL, "
        "NULL, NULL, 'test', NULL, NULL)",
        db::Params().add(seq));
  }
  host.exec("COMMIT");
  // A seq nobody reserved is refused.
  expect_sqlstate(host,
                  "SELECT issue_command(7, 99, now(), now() + interval '1 s', 'mode', 'stop', 0, "
                  "NULL, NULL, NULL, 'test', NULL, NULL)",
                  "22023");
  host.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES (7, 1, 0, now(), 0, 1, '{1000,1001}')");
  EXPECT_EQ(host.exec("SELECT count(*) FROM commands").int64(0, 0), 5);
  EXPECT_EQ(host.exec("SELECT issued_by FROM commands WHERE seq = 2 AND robot_id = 7").text(0, 0),
            host_.name());
  expect_refused(host, "INSERT INTO command_acks VALUES (7, 1, 'executed', '', now(), now())");
  expect_refused(host, "DELETE FROM commands");
  expect_refused(host, "UPDATE commands SET mode = 'back'");
  expect_refused(host, "DROP TABLE commands");
  expect_refused(host, "UPDATE command_sequences SET last_seq = 0");
}

TEST_F(RolesTest, IssueCommandIsIdempotentForAHostReference) {
  db::Connection host = host_.connect();
  const std::string issue =
      "SELECT issue_command(7, NULL, now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, "
      "NULL, NULL, 'test', NULL, NULL, 5, 41)";
  const std::int64_t seq = host.exec(issue).int64(0, 0);
  EXPECT_EQ(host.exec(issue).int64(0, 0), seq);  // a retry after a lost commit reply
  EXPECT_EQ(host.exec("SELECT count(*) FROM commands WHERE host_run = 5").int64(0, 0), 1);
}

TEST_F(RolesTest, OperatorIssuesOnlyStopAndFaultReset) {
  db::Connection op = operator_.connect();
  EXPECT_EQ(op.exec("SELECT operator_command(7, 'stop')").int64(0, 0), 2);
  EXPECT_EQ(op.exec("SELECT operator_command(7, 'fault_reset', 500)").int64(0, 0), 3);
  expect_sqlstate(op, "SELECT operator_command(7, 'forward')", "22023");
  expect_refused(op, kIssueForward);
  expect_refused(op,
                 "SELECT issue_command(7, NULL, now(), now() + interval '1 s', 'twist', NULL, "
                 "NULL, 0.5, 0, 0, 'test', NULL, NULL)");
  op.exec(
      "SELECT issue_command(7, NULL, now(), now() + interval '1 s', 'mode', 'stop', 0, NULL, "
      "NULL, NULL, 'test', NULL, NULL)");
  expect_refused(op,
                 "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) "
                 "VALUES (7, 9, now() + interval '1 s', 'mode', 'stop')");
  expect_refused(op, "INSERT INTO command_acks VALUES (7, 1, 'executed', '', now(), now())");
  EXPECT_EQ(op.exec("SELECT count(*) FROM command_acks").int64(0, 0), 0);
  EXPECT_EQ(op.exec("SELECT count(*) FROM commands WHERE robot_id = 7").int64(0, 0), 4);
  db::Result rules = op.exec("SELECT DISTINCT issued_by FROM commands WHERE seq > 1");
  ASSERT_EQ(rules.rows(), 1);
  EXPECT_EQ(rules.text(0, 0), operator_.name());
}

TEST_F(RolesTest, RobotExecutorSeesAndAcksOnlyItsOwnCommands) {
  db::Connection robot = robot7_.connect();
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
                 "VALUES (7, 5, now() + interval '1 s', 'mode')");
  expect_refused(robot, kIssueForward);
  expect_refused(robot, "SELECT reserve_command_seq(7)");
  expect_refused(robot,
                 "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, "
                 "ranges_mm) VALUES (7, 1, 0, now(), '{}')");
  expect_refused(robot, "UPDATE command_acks SET status = 'rejected'");
  robot.exec("INSERT INTO odometry VALUES (7, now(), 0.1, 0, 0, 0.2, 0, 0)");
  expect_refused(robot, "INSERT INTO odometry VALUES (8, now(), 0.1, 0, 0, 0.2, 0, 0)");
  EXPECT_EQ(robot.exec("SELECT count(*) FROM odometry").int64(0, 0), 1);
  robot.exec("INSERT INTO robot_events VALUES (7, now(), 'lease_expired', 'seq 1')");
  expect_refused(robot, "INSERT INTO robot_events VALUES (8, now(), 'lease_expired', 'seq 1')");
  expect_sqlstate(robot, "INSERT INTO robot_events VALUES (7, now(), 'exploded', '')", "23514");
}

TEST_F(RolesTest, AcksTimedFarFromTheDatabaseClockAreRefused) {
  db::Connection owner = database_.connect();
  owner.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) VALUES "
      "(7, 2, now() + interval '1 min', 'mode', 'stop'), "
      "(7, 3, now() + interval '1 min', 'mode', 'stop')");
  db::Connection robot = robot7_.connect();
  for (const char* times :
       {"now() + interval '1 hour', NULL", "now(), now() + interval '1 hour'",
        "now() - interval '31 days', NULL", "now(), now() - interval '1 minute'",
        "'infinity', NULL", "now(), 'infinity'"}) {
    expect_sqlstate(
        robot, std::string("INSERT INTO command_acks VALUES (7, 1, 'executed', '', ") + times + ")",
        "23514");
  }
  // Late but plausible (held back by an outage) is fine, and the database stamps it.
  robot.exec(
      "INSERT INTO command_acks VALUES (7, 1, 'executed', '', now() - interval '2 hours', "
      "now() - interval '2 hours')");
  robot.exec(
      "INSERT INTO command_acks (robot_id, seq, status, reason, received_at, stored_at) VALUES "
      "(7, 2, 'rejected', 'x', now(), '2001-01-01')");
  EXPECT_EQ(owner
                .exec("SELECT count(*) FROM command_acks WHERE stored_at > now() - interval '1 "
                      "minute' AND stored_at < now() + interval '1 minute'")
                .int64(0, 0),
            2);
}

TEST_F(RolesTest, AnalystReadsEverythingAndWritesNothing) {
  db::Connection analyst = analyst_.connect();
  EXPECT_EQ(analyst.exec("SELECT count(*) FROM commands").int64(0, 0), 2);
  EXPECT_EQ(analyst.exec("SELECT count(*) FROM command_latency").int64(0, 0), 2);
  analyst.exec("SELECT * FROM nearest_obstacle_per_second(7, '-infinity', 'infinity')");
  analyst.exec("SELECT count(*) FROM odometry");
  analyst.exec("SELECT count(*) FROM host_run_scans");
  // Provisioning made its sessions read-only by default and bounded in time.
  EXPECT_EQ(analyst.exec("SHOW default_transaction_read_only").text(0, 0), "on");
  EXPECT_EQ(analyst.exec("SHOW statement_timeout").text(0, 0), "30s");
  EXPECT_EQ(analyst.exec("SHOW idle_in_transaction_session_timeout").text(0, 0), "1min");
  // Read-only is only a default (a session may change it), so privileges must refuse the rest.
  analyst.exec("SET SESSION CHARACTERISTICS AS TRANSACTION READ WRITE");
  expect_refused(analyst,
                 "INSERT INTO commands (robot_id, seq, expires_at, kind) "
                 "VALUES (7, 9, now() + interval '1 s', 'mode')");
  expect_refused(analyst, kIssueForward);
  expect_refused(analyst, "SELECT operator_command(7, 'stop')");
  expect_refused(analyst, "INSERT INTO laser_points VALUES (1, 1, 1, 1, 1, 't')");
  expect_refused(analyst, "DELETE FROM laser_scans");
  expect_refused(analyst, "INSERT INTO odometry VALUES (7, now(), 0, 0, 0, 0, 0, 0)");
  expect_refused(analyst, "CREATE TEMP TABLE scratch (x integer)");
  expect_refused(analyst, "SELECT lo_create(0)");
  expect_refused(analyst, "SELECT lo_from_bytea(0, '\\x00')");
  expect_refused(analyst, "SELECT relay_provision_login('mallory', 'host')");
}

TEST_F(RolesTest, StatementTimeoutEndsALongAnalystQuery) {
  db::Connection analyst = analyst_.connect();
  analyst.exec("SET statement_timeout = '100ms'");  // the provisioned 30 s, shortened for the test
  expect_sqlstate(analyst, "SELECT pg_sleep(2)", "57014");  // query_canceled
}

TEST_F(RolesTest, HostAndRobotMayStageInTemporaryTables) {
  db::Connection host = host_.connect();
  host.exec("CREATE TEMP TABLE staging (x integer)");
  db::Connection robot = robot7_.connect();
  robot.exec("CREATE TEMP TABLE staging (x integer)");
}

// A flood of analyst sessions stops at the analyst login's connection limit, and the robot and
// the host still get in. Superusers are exempt from the limit, so the test connects as the login.
TEST_F(RolesTest, AnalystConnectionLimitHoldsAndLeavesRoomForRobotAndHost) {
  relay::testing::TestLogin analyst(database_, "analyst", std::nullopt, 3);
  std::vector<std::unique_ptr<db::Connection>> sessions;
  for (int i = 0; i < 3; ++i) sessions.push_back(std::make_unique<db::Connection>(analyst.dsn()));
  try {
    db::Connection one_more(analyst.dsn());
    ADD_FAILURE() << "a fourth session was allowed";
  } catch (const db::ConnectionError& e) {
    // SQLSTATE 53300; libpq reports no SQLSTATE for a refused connection, only its message.
    EXPECT_NE(std::string(e.what()).find("too many connections for role"), std::string::npos)
        << e.what();
  }
  db::Connection robot = robot7_.connect();
  db::Connection host = host_.connect();
  EXPECT_EQ(robot.exec("SELECT count(*) FROM commands").int64(0, 0), 1);
  db::Connection owner = database_.connect();
  EXPECT_EQ(owner
                .exec("SELECT rolconnlimit FROM pg_roles WHERE rolname = $1",
                      db::Params().add(analyst.name()))
                .int64(0, 0),
            3);
  sessions.clear();
}

TEST_F(RolesTest, ProvisioningSetsDefaultLimitsAndRobotLogins) {
  db::Connection owner = database_.connect();
  db::Result r = owner.exec(
      "SELECT rolname, rolconnlimit FROM pg_roles WHERE rolname IN ($1, $2, $3, $4) "
      "ORDER BY rolconnlimit",
      db::Params()
          .add(host_.name())
          .add(robot7_.name())
          .add(analyst_.name())
          .add(operator_.name()));
  ASSERT_EQ(r.rows(), 4);
  EXPECT_EQ(r.int64(0, 1), 4);
  EXPECT_EQ(r.int64(1, 1), 4);
  EXPECT_EQ(r.int64(2, 1), 8);
  EXPECT_EQ(r.text(2, 0), host_.name());
  EXPECT_EQ(r.int64(3, 1), 10);
  EXPECT_EQ(r.text(3, 0), analyst_.name());
  EXPECT_EQ(owner
                .exec("SELECT robot_id FROM robot_logins WHERE role_name = $1",
                      db::Params().add(robot7_.name()))
                .int64(0, 0),
            7);
  expect_sqlstate(owner, "SELECT relay_provision_login('x_robot', 'robot')", "22023");
  expect_sqlstate(owner, "SELECT relay_provision_login('x_root', 'root')", "22023");
}

}  // namespace
}  // namespace relay

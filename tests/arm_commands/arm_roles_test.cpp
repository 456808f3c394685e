// Who may do what with the arm tables (schema/016), tried with real logins provisioned the way
// the product provisions them: arms see and ack only their own arm's commands, the host issues
// for any arm and never acks, analysts read, and nobody updates or deletes.
#include <gtest/gtest.h>

#include <string>

#include "arm_sql.hpp"
#include "arm_test_support.hpp"
#include "relay/db/error.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using arm_test::expect_refused;
using arm_test::expect_sqlstate;

class ArmRolesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db::Connection writer = host_.connect();
    seq3_ = arm_test::issue(writer, arm_test::pick_command(writer, 3, 1));
    seq4_ = arm_test::issue(writer, arm_test::pick_command(writer, 4, 2));
  }

  // An ack of arm `arm_id`'s command `seq`, as arm_sql::kArmAckSql takes it.
  static db::Params ack(std::int32_t arm_id, std::int64_t seq, const char* status = "executed",
                        std::optional<std::string> pick = std::nullopt) {
    db::Params p;
    p.add(arm_id).add(seq).add(status).add(std::string(status) == "rejected" ? "no reach" : "");
    p.add(pick).add("now");
    if (std::string(status) == "executed") {
      p.add("now");
    } else {
      p.add_null();
    }
    return p;
  }
  static constexpr const char* kPlainAckSql =
      "INSERT INTO arm_command_acks (arm_id, seq, status, reason, pick_outcome, received_at, "
      "executed_at) VALUES ($1::integer, $2::bigint, $3::text, $4::text, $5::text, "
      "$6::timestamptz, $7::timestamptz)";

  testing::TestDatabase database_;
  testing::TestLogin host_{database_, "host"};
  testing::TestLogin arm3_{database_, "arm", 3};
  testing::TestLogin arm4_{database_, "arm", 4};
  testing::TestLogin analyst_{database_, "analyst"};
  testing::TestLogin operator_{database_, "operator"};
  testing::TestLogin robot7_{database_, "robot", 7};
  std::int64_t seq3_ = 0;
  std::int64_t seq4_ = 0;
};

TEST_F(ArmRolesTest, AnArmSeesFetchesAndAcksOnlyItsOwnCommands) {
  db::Connection arm = arm3_.connect();
  arm.exec("SET extra_float_digits = 3");
  db::Result visible = arm.exec("SELECT arm_id, seq FROM arm_commands");
  ASSERT_EQ(visible.rows(), 1);
  EXPECT_EQ(visible.int64(0, 0), 3);
  // Asking for arm 4's commands by name returns nothing: row security, not the client, decides.
  EXPECT_EQ(arm.exec(arm_sql::kArmFetchSql, db::Params().add(4).add(0).add(100)).rows(), 0);
  db::Result pending = arm.exec(arm_sql::kArmFetchSql, db::Params().add(3).add(0).add(100));
  ASSERT_EQ(pending.rows(), 1);
  EXPECT_EQ(pending.int64(0, 0), seq3_);

  EXPECT_EQ(arm.exec(arm_sql::kArmAckSql, ack(3, seq3_, "executed", "picked")).affected_rows(), 1);
  EXPECT_EQ(arm.exec(arm_sql::kArmFetchSql, db::Params().add(3).add(0).add(100)).rows(), 0);
  EXPECT_EQ(arm.exec(arm_sql::kArmLastHandledSeqSql, db::Params().add(3)).int64(0, 0), seq3_);

  // Another arm's command: the row is outside the login's row security.
  const std::string message = expect_refused(arm, kPlainAckSql, ack(4, seq4_));
  EXPECT_NE(message.find("row-level security"), std::string::npos) << message;
  // Also through the retry form: ON CONFLICT DO NOTHING does not get around it.
  expect_refused(arm, arm_sql::kArmAckSql, ack(4, seq4_));
  // A command that does not exist.
  expect_sqlstate(arm, kPlainAckSql, ack(3, 999), "23503");
  EXPECT_EQ(arm.exec("SELECT count(*) FROM arm_command_acks").int64(0, 0), 1);

  // Arm 4 still sees its own command pending, and nothing of arm 3's.
  db::Connection other = arm4_.connect();
  EXPECT_EQ(other.exec(arm_sql::kArmFetchSql, db::Params().add(4).add(0).add(100)).rows(), 1);
  EXPECT_EQ(other.exec("SELECT count(*) FROM arm_command_acks").int64(0, 0), 0);
}

TEST_F(ArmRolesTest, AnArmCannotIssueChangeOrDeleteAnything) {
  db::Connection arm = arm3_.connect();
  arm.exec(arm_sql::kArmAckSql, ack(3, seq3_));
  const std::string message = expect_refused(
      arm,
      "INSERT INTO arm_commands (arm_id, seq, expires_at, base_deg, shoulder_deg, elbow_deg, "
      "gripper, at_pick_time) VALUES (3, 9, now() + interval '5 s', 0, 0, 0, 'open', "
      "now() + interval '1 s')");
  EXPECT_NE(message.find("permission denied for table arm_commands"), std::string::npos) << message;
  expect_refused(arm, arm_sql::kIssueArmCommandSql,
                 arm_test::issue_params(arm_test::pick_command(arm, 3, 1)));
  expect_refused(arm, "SELECT reserve_arm_command_seq(3)");
  expect_refused(arm, "UPDATE arm_commands SET base_deg = 0");
  expect_refused(arm, "DELETE FROM arm_commands");
  expect_refused(arm, "UPDATE arm_command_acks SET status = 'rejected'");
  expect_refused(arm, "DELETE FROM arm_command_acks");
  expect_refused(arm, "TRUNCATE arm_command_acks");
  // Nothing of the robots' or the camera's.
  expect_refused(arm, "SELECT count(*) FROM commands");
  expect_refused(arm, "INSERT INTO command_acks VALUES (7, 1, 'executed', '', now(), now())");
  expect_refused(arm, "SELECT count(*) FROM part_observations");
  expect_refused(arm, "CREATE TEMP TABLE staging (x integer)");
  // Its provisioning bounds an open transaction, as for the robots.
  EXPECT_EQ(arm.exec("SHOW idle_in_transaction_session_timeout").text(0, 0), "5s");
}

TEST_F(ArmRolesTest, TheHostIssuesForAnyArmButNeverAcksChangesOrDeletes) {
  db::Connection host = host_.connect();
  EXPECT_EQ(host.exec("SELECT count(*) FROM arm_commands").int64(0, 0), 2);
  EXPECT_GT(arm_test::issue(host, arm_test::pick_command(host, 5, 3)), 0);
  const std::string message = expect_refused(
      host,
      "INSERT INTO arm_commands (arm_id, seq, expires_at, base_deg, shoulder_deg, elbow_deg, "
      "gripper, at_pick_time) VALUES (3, 9, now() + interval '5 s', 0, 0, 0, 'open', "
      "now() + interval '1 s')");
  EXPECT_NE(message.find("permission denied for table arm_commands"), std::string::npos) << message;
  expect_refused(host, kPlainAckSql, ack(3, seq3_));
  expect_refused(host, "UPDATE arm_commands SET base_deg = 0");
  expect_refused(host, "DELETE FROM arm_commands");
  expect_refused(host, "TRUNCATE arm_commands");
  expect_refused(host, "UPDATE arm_command_sequences SET last_seq = 0");
  expect_refused(host, "INSERT INTO arm_events VALUES (3, now(), 'started', '')");
  expect_refused(host, "INSERT INTO arm_logins VALUES ('mallory', 3)");
  // It reads the outcomes to continue its schedule.
  db::Connection arm = arm3_.connect();
  arm.exec(arm_sql::kArmAckSql, ack(3, seq3_, "rejected"));
  EXPECT_EQ(host.exec("SELECT status || ':' || reason FROM arm_command_acks").text(0, 0),
            "rejected:no reach");
}

TEST_F(ArmRolesTest, AnalystsAndOperatorsReadEverythingAndWriteNothing) {
  db::Connection arm = arm3_.connect();
  arm.exec(arm_sql::kArmAckSql, ack(3, seq3_, "executed", "missed"));
  arm.exec(arm_sql::kArmEventSql, db::Params().add(3).add("now").add("started").add(""));
  for (const testing::TestLogin* login : {&analyst_, &operator_}) {
    SCOPED_TRACE(login->name());
    db::Connection reader = login->connect();
    EXPECT_EQ(reader.exec("SELECT count(*) FROM arm_commands").int64(0, 0), 2);
    EXPECT_EQ(reader.exec("SELECT count(*) FROM arm_command_acks").int64(0, 0), 1);
    EXPECT_EQ(reader.exec("SELECT count(*) FROM arm_events").int64(0, 0), 1);
    EXPECT_EQ(reader.exec("SELECT count(*) FROM arm_command_latency").int64(0, 0), 2);
    reader.exec("SET SESSION CHARACTERISTICS AS TRANSACTION READ WRITE");
    expect_refused(reader, arm_sql::kIssueArmCommandSql,
                   arm_test::issue_params(arm_test::pick_command(reader, 3, 1)));
    expect_refused(reader, kPlainAckSql, ack(4, seq4_));
    expect_refused(reader, "UPDATE arm_command_acks SET status = 'rejected'");
    expect_refused(reader, "DELETE FROM arm_commands");
    expect_refused(reader, "INSERT INTO arm_events VALUES (3, now(), 'started', 'x')");
  }
  db::Connection analyst = analyst_.connect();
  EXPECT_EQ(analyst.exec("SELECT count(*) FROM arm_logins").int64(0, 0), 2);
  EXPECT_EQ(analyst.exec("SELECT count(*) FROM arm_command_sequences").int64(0, 0), 2);
}

// The robot's executor login is no arm: it reads no arm commands and acks none.
TEST_F(ArmRolesTest, ARobotLoginIsNotAnArm) {
  db::Connection robot = robot7_.connect();
  expect_refused(robot, "SELECT count(*) FROM arm_commands");
  expect_refused(robot, kPlainAckSql, ack(3, seq3_));
}

TEST_F(ArmRolesTest, ArmEventsAreAnArmsOwnAndKnown) {
  db::Connection arm = arm3_.connect();
  arm.exec(arm_sql::kArmEventSql,
           db::Params().add(3).add("now").add("lease_expired").add("seq " + std::to_string(seq3_)));
  // A repeat after a lost commit reply stores nothing.
  arm.exec("INSERT INTO arm_events VALUES (3, '2026-12-17 10:00+00', 'link_lost', 'serial')");
  EXPECT_EQ(arm.exec(arm_sql::kArmEventSql,
                     db::Params().add(3).add("2026-12-17 10:00+00").add("link_lost").add("serial"))
                .affected_rows(),
            0);
  expect_refused(arm, "INSERT INTO arm_events VALUES (4, now(), 'started', '')");
  expect_sqlstate(arm, "INSERT INTO arm_events VALUES (3, now(), 'exploded', '')", "23514");
  expect_sqlstate(arm, "INSERT INTO arm_events VALUES (3, now(), 'fault', repeat('x', 501))",
                  "23514");
  EXPECT_EQ(arm.exec("SELECT count(*) FROM arm_events").int64(0, 0), 2);
  db::Connection other = arm4_.connect();
  EXPECT_EQ(other.exec("SELECT count(*) FROM arm_events").int64(0, 0), 0);
}

TEST_F(ArmRolesTest, ProvisioningMakesArmLoginsInTheirGroupWithTheirArm) {
  db::Connection owner = database_.connect();
  db::Result r = owner.exec(
      "SELECT r.rolconnlimit, l.arm_id, pg_has_role(r.rolname, 'relay_arm', 'MEMBER'), "
      "pg_has_role(r.rolname, 'relay_executor', 'MEMBER') FROM pg_roles r JOIN arm_logins l ON "
      "l.role_name = r.rolname WHERE r.rolname = $1",
      db::Params().add(arm3_.name()));
  ASSERT_EQ(r.rows(), 1);
  EXPECT_EQ(r.int64(0, 0), 4);
  EXPECT_EQ(r.int64(0, 1), 3);
  EXPECT_EQ(r.text(0, 2), "t");
  EXPECT_EQ(r.text(0, 3), "f");
  // Re-provisioning moves the login to another arm: it then sees that arm's commands.
  owner.exec("SELECT relay_provision_login($1, 'arm', 4, 2)", db::Params().add(arm3_.name()));
  db::Connection moved = arm3_.connect();
  EXPECT_EQ(moved.exec("SELECT string_agg(arm_id::text, ',') FROM arm_commands").text(0, 0), "4");
  for (const char* bad : {"SELECT relay_provision_login('x_arm', 'arm')",
                          "SELECT relay_provision_login('x_arm', 'arm', 0)",
                          "SELECT relay_provision_login('x_root', 'root')"}) {
    const std::string message = expect_sqlstate(owner, bad, "22023");
    EXPECT_NE(message.find(std::string(bad).find("root") != std::string::npos
                               ? "is not host, robot, arm, analyst or operator"
                               : "an arm login needs its arm id"),
              std::string::npos)
        << message;
  }
  // Only the owner provisions.
  db::Connection host = host_.connect();
  expect_refused(host, "SELECT relay_provision_login('mallory', 'arm', 3)");
}

}  // namespace
}  // namespace relay

// arm_command_acks (schema/016): exactly one ack per command, outcomes that say what happened
// (a rejection why, only an executed pick a pick outcome), stamped by the database's clock.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "arm_sql.hpp"
#include "arm_test_support.hpp"
#include "relay/db/error.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using arm_test::expect_sqlstate;

class ArmAcksTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db::Connection writer = host_.connect();
    pick_ = arm_test::issue(writer, arm_test::pick_command(writer, 3, 11));
    signing::ArmCommand place = arm_test::pick_command(writer, 3, 11);
    place.gripper = std::string(signing::kGripperOpen);
    place.rule = "place_in_bin";
    place_ = arm_test::issue(writer, place);
    signing::ArmCommand home = arm_test::pick_command(writer, 3, 1);
    home.part_id.reset();
    home.rule = "home";
    home_ = arm_test::issue(writer, home);
  }
  std::string insert_ack(std::int64_t seq, const std::string& values) {
    return "INSERT INTO arm_command_acks (arm_id, seq, status, reason, pick_outcome, "
           "received_at, executed_at) VALUES (3, " +
           std::to_string(seq) + ", " + values + ")";
  }

  testing::TestDatabase database_;
  testing::TestLogin host_{database_, "host"};
  testing::TestLogin arm3_{database_, "arm", 3};
  std::int64_t pick_ = 0;
  std::int64_t place_ = 0;
  std::int64_t home_ = 0;
};

TEST_F(ArmAcksTest, ExactlyOneAckPerCommand) {
  db::Connection arm = arm3_.connect();
  arm.exec(insert_ack(pick_, "'executed', '', 'picked', now(), now()"));
  const std::string message =
      expect_sqlstate(arm, insert_ack(pick_, "'rejected', 'again', NULL, now(), NULL"), "23505");
  EXPECT_NE(message.find("arm_command_acks_pkey"), std::string::npos) << message;
  // The retry form stores nothing and leaves the first ack as it was.
  EXPECT_EQ(
      arm.exec(
             arm_sql::kArmAckSql,
             db::Params().add(3).add(pick_).add("expired").add("").add_null().add("now").add_null())
          .affected_rows(),
      0);
  EXPECT_EQ(arm.exec("SELECT status || ':' || pick_outcome FROM arm_command_acks").text(0, 0),
            "executed:picked");
}

TEST_F(ArmAcksTest, OutcomesMustSayWhatHappened) {
  db::Connection arm = arm3_.connect();
  struct Case {
    std::int64_t seq;
    std::string values;
    std::string says;  // the constraint or message naming the mistake
  };
  const std::vector<Case> cases = {
      {pick_, "'done', '', NULL, now(), NULL", "arm_command_acks_status_known"},
      {pick_, "'rejected', '', NULL, now(), NULL", "arm_command_acks_rejection_reason"},
      {pick_, "'rejected', repeat('x', 501), NULL, now(), NULL", "arm_command_acks_reason_bounded"},
      {pick_, "'executed', '', NULL, now(), NULL", "arm_command_acks_executed_time"},
      {pick_, "'superseded', '', NULL, now(), now()", "arm_command_acks_executed_time"},
      {pick_, "'executed', '', 'dropped', now(), now()", "arm_command_acks_pick_known"},
      {pick_, "'expired', '', 'missed', now(), NULL", "arm_command_acks_pick_when_executed"},
      {place_, "'executed', '', 'picked', now(), now()", "on a command that picks no part"},
      {home_, "'executed', '', 'missed', now(), now()", "on a command that picks no part"},
  };
  for (const Case& c : cases) {
    const std::string message = expect_sqlstate(arm, insert_ack(c.seq, c.values), "23514");
    EXPECT_NE(message.find(c.says), std::string::npos) << c.values << ": " << message;
  }
  EXPECT_EQ(arm.exec("SELECT count(*) FROM arm_command_acks").int64(0, 0), 0);
  // Each outcome the arm needs, once each.
  arm.exec(insert_ack(pick_, "'executed', '', 'missed', now(), now()"));
  arm.exec(insert_ack(place_, "'rejected', 'base beyond servo limit', NULL, now(), NULL"));
  arm.exec(insert_ack(home_, "'executed', '', NULL, now(), now()"));
  EXPECT_EQ(arm.exec("SELECT string_agg(status || ':' || coalesce(pick_outcome, '-'), ',' ORDER "
                     "BY seq) FROM arm_command_acks")
                .text(0, 0),
            "executed:missed,rejected:-,executed:-");
}

TEST_F(ArmAcksTest, AcksAreStampedByTheDatabaseAndRefusedFarFromItsClock) {
  db::Connection arm = arm3_.connect();
  for (const char* times :
       {"now() + interval '1 hour', now() + interval '1 hour'", "now(), now() + interval '1 hour'",
        "now() - interval '31 days', now()", "now(), now() - interval '1 minute'",
        "'infinity', now()", "now(), 'infinity'"}) {
    const std::string message = expect_sqlstate(
        arm, insert_ack(pick_, std::string("'executed', '', NULL, ") + times), "23514");
    EXPECT_NE(message.find("ack of seq " + std::to_string(pick_) + " for arm 3"), std::string::npos)
        << times << ": " << message;
  }
  // Late but plausible (held back by an outage) is fine, and the database stamps it.
  arm.exec(insert_ack(pick_,
                      "'executed', '', 'picked', now() - interval '2 hours', "
                      "now() - interval '2 hours'"));
  arm.exec(
      "INSERT INTO arm_command_acks (arm_id, seq, status, reason, received_at, stored_at) VALUES "
      "(3, " +
      std::to_string(place_) + ", 'expired', 'lease over', now(), '2001-01-01')");
  EXPECT_EQ(arm.exec("SELECT count(*) FROM arm_command_acks WHERE abs(extract(epoch FROM "
                     "stored_at - now())) < 60")
                .int64(0, 0),
            2);
}

TEST_F(ArmAcksTest, ARangeOfCommandsIsSupersededInOneStatement) {
  db::Connection arm = arm3_.connect();
  // The arm took the home move and drops the two before it.
  arm.exec(insert_ack(home_, "'executed', '', NULL, now(), now()"));
  EXPECT_EQ(arm.exec(arm_sql::kArmSupersedeSql, db::Params()
                                                    .add(3)
                                                    .add(pick_ - 1)
                                                    .add(home_)
                                                    .add("newer move " + std::to_string(home_))
                                                    .add("now"))
                .affected_rows(),
            2);
  EXPECT_EQ(arm.exec("SELECT string_agg(seq || ':' || status, ',' ORDER BY seq) FROM "
                     "arm_command_acks")
                .text(0, 0),
            std::to_string(pick_) + ":superseded," + std::to_string(place_) + ":superseded," +
                std::to_string(home_) + ":executed");
  EXPECT_EQ(arm.exec(arm_sql::kArmFetchSql, db::Params().add(3).add(0).add(10)).rows(), 0);
}

}  // namespace
}  // namespace relay

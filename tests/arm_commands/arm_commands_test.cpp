// The arm_commands table (schema/016): rows no writer can make dangerous, seqs that only grow
// and commit in order, idempotent batches, and the per-arm wake-up channel.
#include <gtest/gtest.h>

#include <future>
#include <string>
#include <thread>
#include <vector>

#include "arm_sql.hpp"
#include "arm_test_support.hpp"
#include "relay/db/error.hpp"
#include "relay/db/transaction.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using arm_test::expect_sqlstate;
using std::chrono::milliseconds;
using std::chrono::seconds;

// The owner may insert directly, so the table's own checks are what stands between a bad row
// and the arm. A row breaking several constraints is reported by the first evaluated, so a case
// lists each constraint it breaks.
TEST(ArmCommandChecks, PoisonRowsAreRefusedOnInsertNamingTheConstraint) {
  testing::TestDatabase database;
  db::Connection owner = database.connect();
  const std::string insert =
      "INSERT INTO arm_commands (arm_id, seq, issued_at, expires_at, base_deg, shoulder_deg, "
      "elbow_deg, gripper, at_pick_time, part_id, rule, key_id, signature, host_run, host_ref) "
      "VALUES (3, 1, ";
  // issued_at, expires_at, base, shoulder, elbow, gripper, at_pick_time, part, rule, key,
  // signature, host_run, host_ref
  const std::string good_times = "now(), now() + interval '8 s', ";
  const std::string good_pick = "now() + interval '3 s', ";
  struct Case {
    std::string values;
    std::vector<std::string> constraints;
  };
  const Case cases[] = {
      {"'-infinity', now() + interval '8 s', 90, 40, 30, 'closed', now() + interval '3 s', 5, "
       "'', NULL, NULL, NULL, NULL",
       {"arm_commands_times_finite", "arm_commands_lease_bounded"}},
      {"now(), 'infinity', 90, 40, 30, 'closed', now() + interval '3 s', 5, '', NULL, NULL, "
       "NULL, NULL",
       {"arm_commands_times_finite", "arm_commands_lease_bounded"}},
      {"now(), now() + interval '8 s', 90, 40, 30, 'closed', 'infinity', 5, '', NULL, NULL, "
       "NULL, NULL",
       {"arm_commands_times_finite", "arm_commands_pick_in_lease"}},
      // A lease so long its microseconds overflow 64 bits, and one merely too long.
      {"'4713-01-01 BC', '294000-01-01', 90, 40, 30, 'closed', '2026-01-01', 5, '', NULL, "
       "NULL, NULL, NULL",
       {"arm_commands_lease_bounded", "arm_commands_times_plausible"}},
      {"now(), now() + interval '601 s', 90, 40, 30, 'closed', now() + interval '3 s', 5, '', "
       "NULL, NULL, NULL, NULL",
       {"arm_commands_lease_bounded"}},
      {"now() + interval '1 s', now() + interval '1 s', 90, 40, 30, 'closed', "
       "now() + interval '1 s', 5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_lease_positive"}},
      {good_times + "90, 40, 30, 'closed', now() + interval '9 s', 5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_pick_in_lease"}},
      {good_times + "90, 40, 30, 'closed', now() - interval '1 s', 5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_pick_in_lease"}},
      {good_times + "'NaN', 40, 30, 'closed', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_joints_finite", "arm_commands_joints_in_range"}},
      {good_times + "90, 'Infinity', 30, 'closed', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_joints_finite", "arm_commands_joints_in_range"}},
      {good_times + "90, 40, '-Infinity', 'closed', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_joints_finite", "arm_commands_joints_in_range"}},
      {good_times + "180.5, 40, 30, 'closed', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_joints_in_range"}},
      {good_times + "90, -181, 30, 'closed', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_joints_in_range"}},
      {good_times + "90, 40, 1e300, 'closed', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_joints_in_range"}},
      {good_times + "90, 40, 30, 'ajar', " + good_pick + "5, '', NULL, NULL, NULL, NULL",
       {"arm_commands_gripper_known"}},
      {good_times + "90, 40, 30, 'closed', " + good_pick + "0, '', NULL, NULL, NULL, NULL",
       {"arm_commands_part_positive"}},
      {good_times + "90, 40, 30, 'closed', " + good_pick + "5, repeat('r', 201), NULL, NULL, " +
           "NULL, NULL",
       {"arm_commands_text_bounded"}},
      {good_times + "90, 40, 30, 'closed', " + good_pick + "5, '', 'host', '\\x00', NULL, NULL",
       {"arm_commands_signature_shape"}},
      {good_times + "90, 40, 30, 'closed', " + good_pick +
           "5, '', NULL, decode(repeat('00', 64), 'hex'), NULL, NULL",
       {"arm_commands_signature_shape"}},
      {good_times + "90, 40, 30, 'closed', " + good_pick + "5, '', NULL, NULL, 4, NULL",
       {"arm_commands_host_ref_pair"}},
  };
  for (const Case& c : cases) {
    const std::string message = expect_sqlstate(owner, insert + c.values + ")", "23514");
    bool named = false;
    for (const std::string& constraint : c.constraints) {
      named = named || message.find(constraint) != std::string::npos;
    }
    EXPECT_TRUE(named) << c.values << ": " << message;
  }
  EXPECT_EQ(owner.exec("SELECT count(*) FROM arm_commands").int64(0, 0), 0);
  // The edges are allowed: +-180 degrees, the pick at the end of the lease, a signed row.
  owner.exec(insert + good_times + "180, -180, 0, 'open', now() + interval '8 s', NULL, '', " +
             "'host', decode(repeat('ab', 64), 'hex'), NULL, NULL)");
  EXPECT_EQ(owner.exec("SELECT count(*) FROM arm_commands").int64(0, 0), 1);
}

// A lease already over by the database's clock is refused when it is stored, whoever stores it
// and whatever the writer's own clock says; so is a row dated in the database's future.
TEST(ArmCommandChecks, ALeaseAlreadyOverOrAFutureDateIsRefusedByTheDatabaseClock) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  db::Connection owner = database.connect();
  signing::ArmCommand c = arm_test::pick_command(writer, 3, 5);
  c.issued_at -= seconds(20);
  c.at_pick_time = c.issued_at + seconds(5);
  c.expires_at = c.issued_at + seconds(10);  // ended 10 s ago
  std::string message =
      expect_sqlstate(writer, arm_sql::kIssueArmCommandSql, arm_test::issue_params(c), "23514");
  EXPECT_NE(message.find("its lease ended at"), std::string::npos) << message;
  message = expect_sqlstate(owner,
                            "INSERT INTO arm_commands (arm_id, seq, issued_at, expires_at, "
                            "base_deg, shoulder_deg, elbow_deg, gripper, at_pick_time) VALUES "
                            "(3, 1, now() - interval '2 s', now() - interval '1 s', 0, 0, 0, "
                            "'open', now() - interval '1 s')",
                            "23514");
  EXPECT_NE(message.find("its lease ended at"), std::string::npos) << message;

  signing::ArmCommand future = arm_test::pick_command(writer, 3, 5);
  future.issued_at += std::chrono::minutes(6);
  future.at_pick_time = future.issued_at + seconds(1);
  future.expires_at = future.issued_at + seconds(2);
  message = expect_sqlstate(writer, arm_sql::kIssueArmCommandSql, arm_test::issue_params(future),
                            "23514");
  EXPECT_NE(message.find("in the database's future"), std::string::npos) << message;
  EXPECT_EQ(owner.exec("SELECT count(*) FROM arm_commands").int64(0, 0), 0);

  // The database stamps who stored a row and when, whatever the writer sends.
  owner.exec(
      "INSERT INTO arm_commands (arm_id, seq, expires_at, base_deg, shoulder_deg, elbow_deg, "
      "gripper, at_pick_time, issued_by, stored_at) VALUES (3, 1, now() + interval '5 s', 0, 0, "
      "0, 'open', now() + interval '1 s', 'mallory', '2001-01-01')");
  db::Result row = owner.exec(
      "SELECT issued_by = session_user, abs(extract(epoch FROM stored_at - now())) < 60 "
      "FROM arm_commands");
  EXPECT_EQ(row.text(0, 0), "t");
  EXPECT_EQ(row.text(0, 1), "t");
}

TEST(ArmCommandSeqs, ASeqThatDoesNotFollowTheArmsLastIsRefused) {
  testing::TestDatabase database;
  db::Connection owner = database.connect();
  const std::string insert =
      "INSERT INTO arm_commands (arm_id, seq, expires_at, base_deg, shoulder_deg, elbow_deg, "
      "gripper, at_pick_time) VALUES ($1::integer, $2::bigint, now() + interval '5 s', 0, 0, 0, "
      "'open', now() + interval '1 s')";
  owner.exec(insert, db::Params().add(3).add(std::int64_t{5}));
  for (std::int64_t seq : {std::int64_t{5}, std::int64_t{4}, std::int64_t{1}}) {
    const std::string message =
        expect_sqlstate(owner, insert, db::Params().add(3).add(seq), "23505");
    EXPECT_NE(message.find("arm command seq " + std::to_string(seq) +
                           " for arm 3 does not follow the last seq 5"),
              std::string::npos)
        << message;
  }
  // Per arm: another arm starts at 1, and arm 3 goes on above 5.
  owner.exec(insert, db::Params().add(4).add(std::int64_t{1}));
  owner.exec(insert, db::Params().add(3).add(std::int64_t{6}));
  // The first row of an arm is not checked against a last seq, but against seq > 0.
  expect_sqlstate(owner, insert, db::Params().add(9).add(std::int64_t{0}), "23514");
  EXPECT_EQ(owner
                .exec("SELECT string_agg(arm_id || ':' || seq, ',' ORDER BY arm_id, seq) FROM "
                      "arm_commands")
                .text(0, 0),
            "3:5,3:6,4:1");
}

TEST(ArmCommandSeqs, WritersGetReservedSeqsAndAnUnreservedSeqIsRefused) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  EXPECT_EQ(arm_test::issue(writer, arm_test::pick_command(writer, 3, 1)), 1);
  {
    db::Transaction tx(writer);
    const std::int64_t first =
        writer.exec(arm_sql::kReserveArmSeqsSql, db::Params().add(3).add(3)).int64(0, 0);
    EXPECT_EQ(first, 2);
    for (std::int64_t seq = first; seq < first + 3; ++seq) {
      signing::ArmCommand c = arm_test::pick_command(writer, 3, seq);
      c.seq = seq;
      EXPECT_EQ(arm_test::issue(writer, c), seq);
    }
    tx.commit();
  }
  signing::ArmCommand unreserved = arm_test::pick_command(writer, 3, 9);
  unreserved.seq = 99;
  const std::string message = expect_sqlstate(writer, arm_sql::kIssueArmCommandSql,
                                              arm_test::issue_params(unreserved), "22023");
  EXPECT_NE(message.find("was not reserved"), std::string::npos) << message;
  // A seq below the stored ones was reserved once, but it cannot be stored again.
  signing::ArmCommand replay = arm_test::pick_command(writer, 3, 9);
  replay.seq = 2;
  expect_sqlstate(writer, arm_sql::kIssueArmCommandSql, arm_test::issue_params(replay), "23505");
  for (const char* bad :
       {"SELECT reserve_arm_command_seq(3, 0)", "SELECT reserve_arm_command_seq(0, 1)",
        "SELECT reserve_arm_command_seq(3, 100001)"}) {
    expect_sqlstate(writer, bad, "22023");
  }
  EXPECT_EQ(
      writer.exec("SELECT string_agg(seq::text, ',' ORDER BY seq) FROM arm_commands").text(0, 0),
      "1,2,3,4");
  // Issued by the login, stored by the database's clock.
  EXPECT_EQ(writer.exec("SELECT DISTINCT issued_by FROM arm_commands").text(0, 0), host.name());
}

// A batch retried after its commit reply was lost stores nothing twice: each row's
// (host_run, host_ref) gives back the seq it is already stored at.
TEST(ArmCommandSeqs, ABatchRetriedWithItsHostReferencesIsStoredOnce) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  auto issue_batch = [&writer] {
    std::vector<std::int64_t> seqs;
    db::Transaction tx(writer);
    const std::int64_t first =
        writer.exec(arm_sql::kReserveArmSeqsSql, db::Params().add(3).add(3)).int64(0, 0);
    for (std::int64_t i = 0; i < 3; ++i) {
      signing::ArmCommand c = arm_test::pick_command(writer, 3, 10 + i);
      c.seq = first + i;
      seqs.push_back(arm_test::issue(writer, c, 7, 100 + i));
    }
    tx.commit();
    return seqs;
  };
  const std::vector<std::int64_t> first = issue_batch();
  EXPECT_EQ(first, (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(issue_batch(), first);
  EXPECT_EQ(writer.exec("SELECT count(*), max(seq) FROM arm_commands").int64(0, 0), 3);
  // A new reference goes on after the seqs the retry reserved and left as a gap.
  signing::ArmCommand next = arm_test::pick_command(writer, 3, 20);
  EXPECT_EQ(arm_test::issue(writer, next, 7, 200), 7);
  // The same reference for another arm is another command.
  EXPECT_EQ(arm_test::issue(writer, arm_test::pick_command(writer, 4, 10), 7, 100), 1);
}

// Writer B holds arm 3's sequence; writer A's reservation waits for B's commit, so A's higher
// seq can never become visible before B's lower one.
TEST(ArmCommandSeqs, ASecondWriterWaitsForTheFirstAndCommitsInSeqOrder) {
  testing::TestDatabase database;
  testing::TestLogin host_a(database, "host");
  testing::TestLogin host_b(database, "host");
  db::Connection a = host_a.connect();
  db::Connection b = host_b.connect();
  db::Connection observer = database.connect();
  auto visible = [&observer] {
    return std::string(observer
                           .exec("SELECT coalesce(string_agg(seq::text, ',' ORDER BY seq), '') "
                                 "FROM arm_commands")
                           .text(0, 0));
  };
  b.exec("BEGIN");
  signing::ArmCommand cb = arm_test::pick_command(b, 3, 1);
  cb.seq = b.exec(arm_sql::kReserveArmSeqsSql, db::Params().add(3).add(1)).int64(0, 0);
  arm_test::issue(b, cb);

  std::future<std::int64_t> reserved_a = std::async(std::launch::async, [&a] {
    a.exec("BEGIN");
    signing::ArmCommand ca = arm_test::pick_command(a, 3, 2);
    ca.seq = a.exec(arm_sql::kReserveArmSeqsSql, db::Params().add(3).add(1)).int64(0, 0);
    return arm_test::issue(a, ca);
  });
  // Until A is seen waiting on a lock (B's), or a generous deadline fails the test.
  bool waiting = false;
  const auto deadline = std::chrono::steady_clock::now() + seconds(20);
  while (!waiting && std::chrono::steady_clock::now() < deadline) {
    waiting = observer
                  .exec(
                      "SELECT count(*) FROM pg_stat_activity WHERE usename = $1 AND "
                      "wait_event_type = 'Lock'",
                      db::Params().add(host_a.name()))
                  .int64(0, 0) == 1;
    if (!waiting) std::this_thread::sleep_for(milliseconds(10));
  }
  ASSERT_TRUE(waiting) << "writer A never waited for B's reservation";
  EXPECT_EQ(visible(), "");
  b.exec("COMMIT");
  ASSERT_EQ(reserved_a.wait_for(seconds(20)), std::future_status::ready);
  const std::int64_t seq_a = reserved_a.get();
  EXPECT_EQ(seq_a, cb.seq + 1);
  EXPECT_EQ(visible(), std::to_string(cb.seq));
  a.exec("COMMIT");
  EXPECT_EQ(visible(), std::to_string(cb.seq) + "," + std::to_string(seq_a));
}

// Each arm has a channel of its own, woken by its own commands when they commit.
TEST(ArmCommandNotify, EachArmIsWokenOnItsOwnChannelAfterCommit) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  testing::TestLogin arm3(database, "arm", 3);
  db::Connection writer = host.connect();
  db::Connection listener = arm3.connect();
  const std::string channel(listener.exec(arm_sql::kArmChannelSql, db::Params().add(3)).text(0, 0));
  EXPECT_EQ(channel, "relay_arm_commands_3");
  listener.listen(channel);

  {
    db::Transaction tx(writer);
    arm_test::issue(writer, arm_test::pick_command(writer, 3, 1));
    arm_test::issue(writer, arm_test::pick_command(writer, 3, 2));
    tx.commit();
  }
  std::optional<db::Notification> n = arm_test::wait_for_notification(listener);
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->channel, channel);
  EXPECT_EQ(n->payload, "3");
  // Arm 4's command, then arm 3's: what arm 3 hears next is on its own channel only.
  arm_test::issue(writer, arm_test::pick_command(writer, 4, 3));
  arm_test::issue(writer, arm_test::pick_command(writer, 3, 4));
  n = arm_test::wait_for_notification(listener);
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->channel, channel);
  EXPECT_EQ(n->payload, "3");
  // Both of arm 3's transactions were heard and the row is there to fetch.
  EXPECT_EQ(listener.exec("SELECT max(seq) FROM arm_commands").int64(0, 0), 3);
}

}  // namespace
}  // namespace relay

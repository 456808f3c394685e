// Defense in depth in the schema (migration 006): CHECK constraints against poison rows, and
// seqs allocated under a per-robot lock so that commit order can never contradict seq order.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using std::chrono::milliseconds;

// A row breaking several constraints is reported by the first the server evaluates (by name),
// so a case lists every constraint it breaks.
void expect_check_violation(db::Connection& conn, const std::string& sql,
                            const std::vector<std::string>& constraints) {
  try {
    conn.exec(sql);
    ADD_FAILURE() << "accepted: " << sql;
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), "23514") << sql << ": " << e.what();
    bool named = false;
    for (const std::string& c : constraints) {
      named = named || std::string(e.what()).find(c) != std::string::npos;
    }
    EXPECT_TRUE(named) << e.what();
  }
}

// Even the owner, who may insert directly, cannot store a row the robot could not bound.
TEST(CommandChecks, PoisonRowsAreRefusedOnInsert) {
  testing::TestDatabase database;
  db::Connection owner = database.connect();
  const std::string insert =
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode, speed_mps, "
      "vx_mps, rule, key_id, signature) VALUES (7, 1, ";
  struct Case {
    std::string values;
    std::vector<std::string> constraints;
  };
  const Case cases[] = {
      {"'-infinity', now() + interval '1 s', 'mode', 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_times_finite", "commands_lease_bounded"}},
      {"now(), 'infinity', 'mode', 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_times_finite", "commands_lease_bounded"}},
      // The issue's lease bypass: a lifetime that overflows a 64-bit microsecond difference.
      {"'4713-01-01 BC', '294000-01-01', 'mode', 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_lease_bounded", "commands_times_plausible"}},
      {"now(), now(), 'mode', 'forward', 0.2, NULL, '', NULL, NULL", {"commands_lease_positive"}},
      {"now(), now() - interval '1 s', 'mode', 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_lease_positive"}},
      {"now(), now() + interval '2 hours', 'mode', 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_lease_bounded"}},
      {"'1999-12-31', '1999-12-31 00:00:01', 'mode', 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_times_plausible"}},
      {"now(), now() + interval '1 s', 'mode', 'forward', 'NaN', NULL, '', NULL, NULL",
       {"commands_numbers_finite"}},
      {"now(), now() + interval '1 s', 'twist', NULL, NULL, 'Infinity', '', NULL, NULL",
       {"commands_numbers_finite"}},
      {"now(), now() + interval '1 s', repeat('m', 33), 'forward', 0.2, NULL, '', NULL, NULL",
       {"commands_text_bounded"}},
      {"now(), now() + interval '1 s', 'mode', repeat('f', 1000000), 0.2, NULL, '', NULL, NULL",
       {"commands_text_bounded"}},
      {"now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, repeat('r', 201), NULL, "
       "NULL",
       {"commands_text_bounded"}},
      {"now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, '', 'host', '\\x00'",
       {"commands_signature_shape"}},
      {"now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, '', NULL, "
       "decode(repeat('00', 64), 'hex')",
       {"commands_signature_shape"}},
  };
  for (const Case& c : cases) {
    expect_check_violation(owner, insert + c.values + ")", c.constraints);
  }
  owner.exec(insert +
             "now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, '', 'host', "
             "decode(repeat('ab', 64), 'hex'))");
}

// Writers reach the same constraints through issue_command.
TEST(CommandChecks, IssueCommandRefusesPoisonRowsFromAWriter) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  expect_check_violation(writer,
                         "SELECT issue_command(7, NULL, now(), 'infinity', 'mode', 'forward', 0.2, "
                         "NULL, NULL, NULL, '', NULL, NULL)",
                         {"commands_times_finite", "commands_lease_bounded"});
  expect_check_violation(writer,
                         "SELECT issue_command(7, NULL, now(), now() + interval '1 s', 'twist', "
                         "NULL, NULL, 'NaN', 0, 0, '', NULL, NULL)",
                         {"commands_numbers_finite"});
  EXPECT_EQ(database.connect().exec("SELECT count(*) FROM commands").int64(0, 0), 0);
}

// Issue 10, defect 3: writer B reserves a seq and stays open; writer A's reservation for the
// same robot waits for B's commit, so A's higher seq can never be visible before B's lower one
// and a robot that has read A's row has already been able to read B's.
TEST(CommandSeqs, ASecondWriterWaitsForTheFirstAndCommitsInSeqOrder) {
  testing::TestDatabase database;
  testing::TestLogin host_a(database, "host");
  testing::TestLogin host_b(database, "host");
  db::Connection a = host_a.connect();
  db::Connection b = host_b.connect();
  db::Connection observer = database.connect();
  const std::string issue =
      "SELECT issue_command(7, $1, now(), now() + interval '1 s', 'mode', 'forward', 0.2, NULL, "
      "NULL, NULL, 'test', NULL, NULL)";
  auto visible = [&observer] {
    return std::string(
        observer.exec("SELECT coalesce(string_agg(seq::text, ',' ORDER BY seq), '') FROM commands")
            .text(0, 0));
  };

  b.exec("BEGIN");
  const std::int64_t seq_b = b.exec("SELECT reserve_command_seq(7)").int64(0, 0);
  b.exec(issue, db::Params().add(seq_b));

  std::future<std::int64_t> reserved_a = std::async(std::launch::async, [&a, &issue] {
    a.exec("BEGIN");
    const std::int64_t seq = a.exec("SELECT reserve_command_seq(7)").int64(0, 0);
    a.exec(issue, db::Params().add(seq));
    return seq;
  });
  EXPECT_EQ(reserved_a.wait_for(milliseconds(500)), std::future_status::timeout)
      << "writer A got a seq while B held the robot's sequence";
  // A waits on B's lock, not on anything else.
  EXPECT_EQ(observer
                .exec("SELECT wait_event_type FROM pg_stat_activity WHERE usename = $1",
                      db::Params().add(host_a.name()))
                .text(0, 0),
            "Lock");
  EXPECT_EQ(visible(), "");

  b.exec("COMMIT");
  EXPECT_EQ(visible(), std::to_string(seq_b));
  ASSERT_EQ(reserved_a.wait_for(milliseconds(5000)), std::future_status::ready);
  const std::int64_t seq_a = reserved_a.get();
  EXPECT_EQ(seq_a, seq_b + 1);
  EXPECT_EQ(visible(), std::to_string(seq_b));  // A has not committed yet
  a.exec("COMMIT");
  EXPECT_EQ(visible(), std::to_string(seq_b) + "," + std::to_string(seq_a));
}

// A writer that rolls back leaves a gap, never a row that commits later below a seq the robot
// has already read.
TEST(CommandSeqs, ARolledBackReservationLeavesAGapOnly) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  writer.exec("BEGIN");
  EXPECT_EQ(writer.exec("SELECT reserve_command_seq(7, 3)").int64(0, 0), 1);
  writer.exec("ROLLBACK");
  EXPECT_EQ(writer
                .exec("SELECT issue_command(7, NULL, now(), now() + interval '1 s', 'mode', "
                      "'stop', 0, NULL, NULL, NULL, 'test', NULL, NULL)")
                .int64(0, 0),
            1);  // the rolled-back block was never handed out
  writer.exec("BEGIN");
  const std::int64_t first = writer.exec("SELECT reserve_command_seq(7, 2)").int64(0, 0);
  EXPECT_EQ(first, 2);
  writer.exec(
      "SELECT issue_command(7, $1, now(), now() + interval '1 s', 'mode', 'stop', 0, NULL, NULL, "
      "NULL, 'test', NULL, NULL)",
      db::Params().add(first + 1));
  writer.exec("COMMIT");  // seq 2 stays a gap: reserved, never issued
  EXPECT_EQ(writer.exec("SELECT string_agg(seq::text, ',' ORDER BY seq) FROM commands").text(0, 0),
            "1,3");
}

// A backlog of 10,000 commands issued in one transaction (issue 10, defect 5) must cost the same
// per row whatever its size. The seq trigger of 001 read max(seq), which on a fresh table the
// planner makes an aggregate over every index entry of the robot, cached for the session: the
// buffers touched grew with the square of the block (176,000 for 3,000 rows against 30,000 once
// fixed by 008). Counted in buffers, not seconds, so a busy machine cannot fail it.
TEST(CommandSeqs, IssuingALargeBlockOnAFreshTableIsLinear) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  constexpr int kRows = 6000;
  writer.exec("BEGIN");
  const std::int64_t first =
      writer.exec("SELECT reserve_command_seq(7, $1::integer)", db::Params().add(kRows))
          .int64(0, 0);
  db::Result plan = writer.exec(
      "EXPLAIN (ANALYZE, BUFFERS, COSTS OFF, TIMING OFF) SELECT count(issue_command(7, $1 + g, "
      "now(), now() + interval '5 s', 'mode', 'forward', 0.1, NULL, NULL, NULL, 'x', 'k', "
      "decode(repeat('ab', 64), 'hex'))) FROM generate_series(0, $2::integer - 1) g",
      db::Params().add(first).add(kRows));
  writer.exec("COMMIT");
  std::int64_t hits = -1;
  for (int i = 0; i < plan.rows() && hits < 0; ++i) {
    const std::string line(plan.text(i, 0));
    const std::size_t at = line.find("shared hit=");
    if (at != std::string::npos) hits = std::stoll(line.substr(at + 11));
  }
  ASSERT_GE(hits, 0) << "no buffer counts in the plan";
  EXPECT_LT(hits, 30 * kRows) << hits << " buffer hits for " << kRows << " rows";
  EXPECT_EQ(writer.exec("SELECT count(*) FROM commands").int64(0, 0), kRows);
}

}  // namespace
}  // namespace relay

// RecordWriter stores acks and motor feedback off the CAN loop: in order, once each, and
// across a server outage, against a real PostgreSQL server.
#include "relay/lower/record_writer.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include "relay/db/migrator.hpp"
#include "relay/time_text.hpp"
#include "stored_acks.hpp"
#include "test_database.hpp"

namespace relay::lower {
namespace {

using std::chrono::milliseconds;

void insert_commands(db::Connection& conn, std::int32_t robot, int count) {
  for (int seq = 1; seq <= count; ++seq) {
    conn.exec(
        "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) "
        "VALUES ($1, $2, clock_timestamp() + interval '1 s', 'mode', 'stop')",
        db::Params().add(robot).add(static_cast<std::int64_t>(seq)));
  }
}

// A fresh database with `commands` stop rows 1..commands for `robot` (acks need their rows), and
// a writer for that robot. Logging at `log_level`: tests that cause errors on purpose mute them.
struct WriterOnFreshDatabase {
  WriterOnFreshDatabase(std::int32_t robot, int commands,
                        spdlog::level::level_enum log_level = spdlog::level::warn)
      : quiet(log_level),
        rows_inserted((insert_commands(admin, robot, commands), true)),
        writer(database.dsn(), robot) {}
  struct LogLevel {
    explicit LogLevel(spdlog::level::level_enum level) { spdlog::set_level(level); }
  } quiet;
  testing::TestDatabase database;
  db::Connection admin = database.connect();
  bool rows_inserted;  // before the writer starts
  RecordWriter writer;
};

AckRow ack(std::int64_t seq) {
  return {seq, AckStatus::kExecuted, "", now_us(), now_us()};
}

// Rows of one wheel are keyed by time: each gets its own millisecond.
FeedbackRow feedback(int wheel, double rpm) {
  static int offset_ms = 0;
  return {
      now_us() + std::chrono::milliseconds(++offset_ms), wheel, rpm, rpm, 0x0637, std::nullopt, ""};
}

TEST(RecordWriter, StoresAcksOnceEachAndFeedbackInTheBackground) {
  WriterOnFreshDatabase on(3, 5);
  db::Connection& admin = on.admin;
  RecordWriter& writer = on.writer;
  writer.add_acks({ack(1), ack(2)});
  writer.add_acks({ack(3), ack(2)});  // a repeated ack (a retried batch) is not stored twice
  writer.add_feedback({feedback(1, 10.0), feedback(2, 20.0)});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(admin.exec("SELECT count(*) FROM command_acks WHERE robot_id = 3").int64(0, 0), 3);
  EXPECT_EQ(admin.exec("SELECT count(*), sum(velocity_rpm) FROM motor_feedback WHERE robot_id = 3")
                .text(0, 1),
            "30");
  const RecordWriterStats stats = writer.stats();
  EXPECT_EQ(stats.acks_written, 4);  // rows handed to the server; one was a no-op there
  EXPECT_EQ(stats.feedback_written, 2);
  EXPECT_EQ(stats.errors, 0);
}

// A history batch sent again after a lost reply (its first commit went through) is not refused
// on the primary key: the rows already stored are skipped and the new ones kept.
TEST(RecordWriter, AHistoryBatchSentAgainKeepsItsNewRows) {
  WriterOnFreshDatabase on(4, 0);
  db::Connection& admin = on.admin;
  RecordWriter& writer = on.writer;
  const FeedbackRow first = feedback(1, 10.0);
  const OdometryRow pose{now_us(), 1.0, 0.5, 0.1, {0.2, 0.0, 0.0}};
  writer.add_feedback({first, feedback(2, 20.0)});
  writer.add_odometry({pose});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  writer.add_feedback({first, feedback(3, 30.0)});
  writer.add_odometry({pose, {pose.time + milliseconds(100), 1.1, 0.5, 0.1, {0.2, 0.0, 0.0}}});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(admin
                .exec("SELECT string_agg(velocity_rpm::text, ',' ORDER BY wheel) FROM "
                      "motor_feedback WHERE robot_id = 4")
                .text(0, 0),
            "10,20,30");
  EXPECT_EQ(admin.exec("SELECT count(*) FROM odometry WHERE robot_id = 4").int64(0, 0), 2);
  EXPECT_EQ(writer.stats().feedback_dropped, 0);
  EXPECT_EQ(writer.stats().errors, 0);
}

TEST(RecordWriter, KeepsEveryAckThroughAServerOutageAndBoundsTheFeedback) {
  spdlog::set_level(spdlog::level::err);
  testing::PrivateCluster cluster;
  {
    db::Connection c(cluster.dsn());
    db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(c);
    insert_commands(c, 1, 6);
  }
  RecordWriterOptions options;
  options.max_pending_feedback = 3;
  RecordWriter writer(cluster.dsn(), 1, options);
  writer.add_acks({ack(1)});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));

  ASSERT_EQ(cluster.run("stop"), 0);
  writer.add_acks({ack(2), ack(3)});
  for (int i = 0; i < 5; ++i) writer.add_feedback({feedback(1, 100.0 + i)});
  // Nothing can be stored now, and nothing is lost for it.
  EXPECT_FALSE(writer.flush(milliseconds(300)));
  EXPECT_GE(writer.stats().errors, 1);
  writer.add_acks({ack(4)});
  ASSERT_EQ(cluster.run("start"), 0);
  ASSERT_TRUE(writer.flush(milliseconds(15000)));

  db::Connection admin(cluster.dsn());
  EXPECT_EQ(
      admin.exec("SELECT string_agg(seq::text, ',' ORDER BY seq) FROM command_acks").text(0, 0),
      "1,2,3,4");
  // The three newest feedback rows survived the bound; the two oldest were dropped, counted.
  EXPECT_EQ(admin
                .exec("SELECT string_agg(velocity_rpm::text, ',' ORDER BY velocity_rpm) FROM "
                      "motor_feedback")
                .text(0, 0),
            "102,103,104");
  EXPECT_EQ(writer.stats().feedback_dropped, 2);
}

using testing::acks_of;

// Issue 10, defect 5: everything older than the newest valid row is acked superseded in one
// statement, after the individual acks queued before it, and never twice.
TEST(RecordWriter, ARangeAckSupersedesEveryRowWithoutAnAckInOneStatement) {
  WriterOnFreshDatabase on(5, 10);
  db::Connection& admin = on.admin;
  RecordWriter& writer = on.writer;
  AckRow rejected3{3, AckStatus::kRejected, "unknown movement mode", now_us(), std::nullopt};
  writer.add_acks(
      {rejected3, ack(7), SupersededRange{0, 9, "superseded by seq 9", now_us()}, ack(9)});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(acks_of(admin, 5),
            "1:superseded,2:superseded,3:rejected,4:superseded,5:superseded,6:superseded,"
            "7:executed,8:superseded,9:executed");
  EXPECT_EQ(admin.exec("SELECT reason FROM command_acks WHERE robot_id = 5 AND seq = 4").text(0, 0),
            "superseded by seq 9");
  EXPECT_EQ(writer.stats().superseded_rows, 6);
  // The same range again (a retry after a lost reply) stores nothing.
  writer.add_acks({SupersededRange{0, 9, "superseded by seq 9", now_us()}});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(writer.stats().superseded_rows, 6);
  EXPECT_EQ(admin.exec("SELECT count(*) FROM command_acks WHERE robot_id = 5").int64(0, 0), 9);
}

// Issue 10, item 8: the database refuses acks timed far in its future. Such an ack used to be
// retried forever, holding back every ack after it; now it is stored with the database's clock.
TEST(RecordWriter, AnAckTheDatabaseRefusesForItsTimesIsStoredWithTheDatabaseClock) {
  WriterOnFreshDatabase on(6, 5, spdlog::level::off);
  db::Connection& admin = on.admin;
  RecordWriter& writer = on.writer;
  const TimePoint robot_clock_ahead = now_us() + std::chrono::hours(2);
  writer.add_acks(
      {ack(1), AckRow{2, AckStatus::kExecuted, "", robot_clock_ahead, robot_clock_ahead}, ack(3),
       SupersededRange{3, 5, "superseded by seq 5", robot_clock_ahead}, ack(5)});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(acks_of(admin, 6), "1:executed,2:executed,3:executed,4:superseded,5:executed");
  db::Result refused = admin.exec(
      "SELECT reason, abs(extract(epoch FROM received_at - stored_at)) < 5, "
      "executed_at IS NOT NULL FROM command_acks WHERE robot_id = 6 AND seq IN (2, 4) "
      "ORDER BY seq");
  ASSERT_EQ(refused.rows(), 2);
  EXPECT_EQ(std::string(refused.text(0, 0)).rfind("(robot clock refused: ", 0), 0u)
      << refused.text(0, 0);
  EXPECT_NE(std::string(refused.text(0, 0)).find("far from the database clock"), std::string::npos)
      << refused.text(0, 0);
  EXPECT_EQ(refused.text(0, 1), "t");  // the database's clock, not the robot's
  EXPECT_EQ(refused.text(0, 2), "t");  // executed, and it says when
  EXPECT_EQ(std::string(refused.text(1, 0)).rfind("superseded by seq 5 (robot clock refused: ", 0),
            0u)
      << refused.text(1, 0);
  EXPECT_EQ(writer.stats().acks_clock_refused, 2);
  EXPECT_EQ(writer.stats().errors, 0);
}

// Issue 10, defect 3: a row committed below seqs the robot has handled (the owner inserting
// late, bypassing issue_command) is found by the sweep and acked superseded with why.
TEST(RecordWriter, TheLateRowSweepAcksRowsBelowTheHandledSeqsWithinItsWindow) {
  WriterOnFreshDatabase on(7, 8, spdlog::level::off);
  db::Connection& admin = on.admin;
  RecordWriter& writer = on.writer;
  writer.add_acks({ack(1), ack(3), ack(5), ack(6), ack(7)});
  writer.add_acks({LateRowSweep{7, 4}});  // seqs 4..7 only
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(acks_of(admin, 7),
            "1:executed,3:executed,4:superseded,5:executed,6:executed,7:executed");
  EXPECT_EQ(admin.exec("SELECT reason FROM command_acks WHERE robot_id = 7 AND seq = 4").text(0, 0),
            "committed after seq 7 had been handled");
  writer.add_acks({LateRowSweep{7, 100000}});
  ASSERT_TRUE(writer.flush(milliseconds(10000)));
  EXPECT_EQ(acks_of(admin, 7),
            "1:executed,2:superseded,3:executed,4:superseded,5:executed,6:executed,7:executed");
  EXPECT_EQ(writer.stats().late_rows, 2);  // 8 is above the handled seq: not touched
}

}  // namespace
}  // namespace relay::lower

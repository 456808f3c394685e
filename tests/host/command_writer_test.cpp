#include "relay/host/command_writer.hpp"

#include <gtest/gtest.h>

#include "relay/time_text.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay::host {
namespace {

decision::Decision decide(MovementMode mode, const std::string& rule) {
  decision::Decision d;
  d.mode = mode;
  d.speed_mps = mode == MovementMode::kStop ? 0.0 : 0.2;
  d.explanation.rule = rule;
  return d;
}

TEST(CommandWriter, IssuesOnChangeAndToRefreshTheLeaseAtSeqsTheDatabaseAssigns) {
  testing::TestDatabase database;
  testing::TestLogin writer(database, "host");
  db::Connection owner = database.connect();
  // Someone else's command first: the host's follow it, whoever took seq 1.
  ASSERT_EQ(owner.exec("SELECT operator_command(5, 'stop')").int64(0, 0), 1);
  outbox::OutboxOptions oo;
  oo.dsn = writer.dsn();
  oo.run = outbox::start_host_run(owner, 5);
  outbox::Outbox outbox(oo);
  outbox.start();
  CommandWriterOptions options;
  options.robot_id = 5;
  options.ttl = std::chrono::milliseconds(400);
  options.refresh_period = std::chrono::milliseconds(150);
  CommandWriter writer_of_commands(outbox, options);

  const TimePoint t0 = now_us();
  CommandWriter& w = writer_of_commands;
  EXPECT_TRUE(w.offer(decide(MovementMode::kForward, "paper.d1_clear"), t0));
  EXPECT_FALSE(w.offer(decide(MovementMode::kForward, "paper.d1_clear"),
                       t0 + std::chrono::milliseconds(100)));
  EXPECT_TRUE(w.offer(decide(MovementMode::kForward, "paper.d1_clear"),
                      t0 + std::chrono::milliseconds(160)));
  EXPECT_TRUE(w.offer(decide(MovementMode::kBackward, "paper.d2_back"),
                      t0 + std::chrono::milliseconds(170)));
  EXPECT_EQ(w.issued(), 3);
  EXPECT_EQ(w.by_rule().at("paper.d1_clear"), 1);  // a refresh is not a new action
  EXPECT_EQ(w.by_rule().at("paper.d2_back"), 1);
  outbox.stop();

  db::Result r = owner.exec(
      "SELECT seq, mode, rule, round(extract(epoch FROM expires_at - issued_at) * 1000) "
      "FROM commands WHERE robot_id = 5 AND host_run IS NOT NULL ORDER BY seq");
  ASSERT_EQ(r.rows(), 3);
  EXPECT_EQ(r.int64(0, 0), 2);
  EXPECT_EQ(r.int64(2, 0), 4);
  EXPECT_EQ(r.text(2, 1), "backward");
  EXPECT_NE(std::string(r.text(2, 2)).find("paper.d2_back"), std::string::npos);
  EXPECT_EQ(r.int64(0, 3), 400);
}

TEST(CommandWriter, ALongExplanationIsCutAtACharacterSoTheCommandIsStillStored) {
  testing::TestDatabase database;
  outbox::OutboxOptions oo;
  oo.dsn = database.dsn();
  outbox::Outbox outbox(oo);
  outbox.start();
  CommandWriter w(outbox, {});
  // 199 bytes, then a two-byte character straddling the 200-byte limit.
  const std::string text = std::string(199, 'x') + "\xc3\xa9 and more";
  EXPECT_TRUE(w.offer(decide(MovementMode::kForward, "fusion.approach"), now_us(), text));
  outbox.stop();
  EXPECT_EQ(outbox.counters().rejected_rows, 0);
  db::Connection conn = database.connect();
  EXPECT_EQ(conn.exec("SELECT octet_length(rule) FROM commands").int64(0, 0), 199);
}

}  // namespace
}  // namespace relay::host

#include "relay/host/command_writer.hpp"

#include <gtest/gtest.h>

#include "relay/shared/time_text.hpp"
#include "test_database.hpp"

namespace relay::host {
namespace {

decision::Decision decide(MovementMode mode, const std::string& rule) {
  decision::Decision d;
  d.mode = mode;
  d.speed_mps = mode == MovementMode::kStop ? 0.0 : 0.2;
  d.explanation.rule = rule;
  return d;
}

TEST(CommandWriter, IssuesOnChangeAndToRefreshTheLeaseContinuingTheStoredSeq) {
  testing::TestDatabase database;
  outbox::OutboxOptions oo;
  oo.dsn = database.dsn();
  outbox::Outbox outbox(oo);
  outbox.start();
  CommandWriterOptions options;
  options.robot_id = 5;
  options.ttl = std::chrono::milliseconds(400);
  options.refresh_period = std::chrono::milliseconds(150);
  CommandWriter writer(outbox, options, /*last_seq=*/41);

  const TimePoint t0 = now_us();
  EXPECT_TRUE(writer.offer(decide(MovementMode::kForward, "paper.d1_clear"), t0));
  EXPECT_FALSE(writer.offer(decide(MovementMode::kForward, "paper.d1_clear"),
                            t0 + std::chrono::milliseconds(100)));
  EXPECT_TRUE(writer.offer(decide(MovementMode::kForward, "paper.d1_clear"),
                           t0 + std::chrono::milliseconds(160)));
  EXPECT_TRUE(writer.offer(decide(MovementMode::kBackward, "paper.d2_back"),
                           t0 + std::chrono::milliseconds(170)));
  EXPECT_EQ(writer.issued(), 3);
  EXPECT_EQ(writer.last_seq(), 44);
  EXPECT_EQ(writer.by_rule().at("paper.d1_clear"), 1);  // a refresh is not a new action
  EXPECT_EQ(writer.by_rule().at("paper.d2_back"), 1);
  outbox.stop();

  db::Connection conn = database.connect();
  db::Result r = conn.exec(
      "SELECT seq, mode, rule, round(extract(epoch FROM expires_at - issued_at) * 1000) "
      "FROM commands WHERE robot_id = 5 ORDER BY seq");
  ASSERT_EQ(r.rows(), 3);
  EXPECT_EQ(r.int64(0, 0), 42);
  EXPECT_EQ(r.int64(2, 0), 44);
  EXPECT_EQ(r.text(2, 1), "backward");
  EXPECT_NE(std::string(r.text(2, 2)).find("paper.d2_back"), std::string::npos);
  EXPECT_EQ(r.int64(0, 3), 400);
}

}  // namespace
}  // namespace relay::host

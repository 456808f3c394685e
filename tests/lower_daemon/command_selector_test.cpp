#include "relay/lower/command_selector.hpp"

#include <gtest/gtest.h>

#include <map>

namespace relay::lower {
namespace {

const TimePoint kNow = TimePoint(std::chrono::seconds(1'800'000'000));

Command row(std::int64_t seq, const std::string& mode, double speed, int ttl_ms = 500) {
  Command c;
  c.robot_id = 1;
  c.seq = seq;
  c.issued_at = kNow - std::chrono::milliseconds(50);
  c.expires_at = kNow + std::chrono::milliseconds(ttl_ms);
  c.kind = "mode";
  c.mode_text = mode;
  c.speed_mps = speed;
  return c;
}

TEST(PlanPoll, NewestValidRunsOthersAreSupersededRejectedOrExpired) {
  const CommandValidator v(1, {}, mecanum::MecanumKinematics{});
  const std::vector<Command> rows = {row(11, "forward", 0.2), row(12, "forward", 9.0),
                                     row(13, "left", 0.2), row(14, "backward", 0.2, -10),
                                     row(15, "sideways", 0.2)};
  const PollPlan plan = plan_poll(v, rows, 10, kNow);
  ASSERT_TRUE(plan.execute.has_value());
  EXPECT_EQ(plan.execute->command.seq, 13);
  EXPECT_EQ(plan.last_seq, 15);
  std::map<std::int64_t, AckStatus> status;
  for (const PlannedAck& a : plan.acks) {
    EXPECT_TRUE(status.emplace(a.seq, a.status).second) << "two acks for seq " << a.seq;
    EXPECT_FALSE(a.reason.empty());
  }
  EXPECT_EQ(status.size(), 4u);  // the executed row is acked once it reaches the drives
  EXPECT_EQ(status[11], AckStatus::kSuperseded);
  EXPECT_EQ(status[12], AckStatus::kRejected);
  EXPECT_EQ(status[14], AckStatus::kExpired);
  EXPECT_EQ(status[15], AckStatus::kRejected);
  EXPECT_EQ(status.count(13), 0u);
}

TEST(PlanPoll, NothingValidMeansNothingRuns) {
  const CommandValidator v(1, {}, mecanum::MecanumKinematics{});
  const PollPlan plan = plan_poll(v, {row(3, "forward", 0.2, -1)}, 2, kNow);
  EXPECT_FALSE(plan.execute.has_value());
  ASSERT_EQ(plan.acks.size(), 1u);
  EXPECT_EQ(plan.acks[0].status, AckStatus::kExpired);
  EXPECT_EQ(plan.last_seq, 3);
  EXPECT_FALSE(plan_poll(v, {}, 2, kNow).execute.has_value());
}

}  // namespace
}  // namespace relay::lower

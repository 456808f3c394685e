// Newest first (issue 10, defect 5): the planner and the cursor against an in-memory model of
// the fetch statement and of command_acks' ON CONFLICT DO NOTHING.
#include "relay/lower/command_selector.hpp"

#include <gtest/gtest.h>

#include <map>

#include "relay/lower/command_cursor.hpp"
#include "test_times.hpp"

namespace relay::lower {
namespace {

using test::kNow;

Command row(std::int64_t seq, const std::string& mode, double speed, int ttl_ms = 500) {
  Command c;
  c.robot_id = 1;
  c.seq = seq;
  c.issued_at = kNow - std::chrono::milliseconds(50);
  c.expires_at = kNow + std::chrono::milliseconds(ttl_ms);
  c.kind = "mode";
  c.mode_text = mode;
  c.speed_mps = speed;
  return as_stored(c);
}

CommandValidator unsigned_validator() {
  SigningPolicy unsigned_ok;
  unsigned_ok.require_signatures = false;
  return CommandValidator(1, {}, mecanum::MecanumKinematics{}, std::move(unsigned_ok));
}

std::vector<FetchedRow> newest_first(std::vector<Command> rows) {
  std::vector<FetchedRow> out;
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) out.push_back({*it, ""});
  return out;
}

TEST(PlanBatch, NewestValidRunsNewerInvalidOnesAreAckedAndEverythingOlderIsOneRange) {
  const CommandValidator v = unsigned_validator();
  const auto rows =
      newest_first({row(11, "forward", 0.2), row(12, "forward", 9.0), row(13, "left", 0.2),
                    row(14, "backward", 0.2, -10), row(15, "sideways", 0.2)});
  const BatchPlan plan = plan_batch(v, rows, 10, kNow);
  ASSERT_TRUE(plan.execute.has_value());
  EXPECT_EQ(plan.execute->command.seq, 13);
  ASSERT_EQ(plan.acks.size(), 2u);
  EXPECT_EQ(plan.acks[0].seq, 15);
  EXPECT_EQ(plan.acks[0].status, AckStatus::kRejected);
  EXPECT_EQ(plan.acks[1].seq, 14);
  EXPECT_EQ(plan.acks[1].status, AckStatus::kExpired);
  // 11 and 12, whatever they are (12 is too fast), and every row not read below them.
  ASSERT_TRUE(plan.superseded.has_value());
  EXPECT_EQ(plan.superseded->after_seq, 10);
  EXPECT_EQ(plan.superseded->below_seq, 13);
  EXPECT_EQ(plan.superseded->reason, "superseded by seq 13");
}

TEST(PlanBatch, UnreadableRowsAreRejectedWithTheirReasonAndNothingValidMeansNothingRuns) {
  const CommandValidator v = unsigned_validator();
  std::vector<FetchedRow> rows = newest_first({row(3, "forward", 0.2, -1)});
  rows.insert(rows.begin(),
              FetchedRow{row(4, "forward", 0.2), "expires_at is not a representable time"});
  const BatchPlan plan = plan_batch(v, rows, 2, kNow);
  EXPECT_FALSE(plan.execute.has_value());
  EXPECT_FALSE(plan.superseded.has_value());
  ASSERT_EQ(plan.acks.size(), 2u);
  EXPECT_EQ(plan.acks[0].reason, "expires_at is not a representable time");
  EXPECT_EQ(plan.acks[1].status, AckStatus::kExpired);
  EXPECT_FALSE(plan_batch(v, {}, 2, kNow).execute.has_value());
  // The next seq needs no range: nothing lies between.
  EXPECT_FALSE(plan_batch(v, newest_first({row(3, "left", 0.2)}), 2, kNow).superseded);
}

TEST(SeqRanges, MergeOverlappingAndAdjacentRangesAndFoldIntoTheFloor) {
  SeqRanges r;
  r.add(50, 60);
  r.add(10, 20);
  r.add(21, 25);  // adjacent: merges
  r.add(70, 80);
  EXPECT_EQ(r.lo_array(), "{10,50,70}");
  EXPECT_EQ(r.hi_array(), "{25,60,80}");
  r.add(24, 72);  // bridges all three
  EXPECT_EQ(r.lo_array(), "{10}");
  EXPECT_EQ(r.hi_array(), "{80}");
  r.add(100, 110);
  EXPECT_EQ(r.absorb_into(5), 5);  // 6..9 not handled yet
  EXPECT_EQ(r.absorb_into(9), 80);
  EXPECT_EQ(r.lo_array(), "{100}");
  EXPECT_EQ(r.absorb_into(200), 200);
  EXPECT_TRUE(r.empty());
  EXPECT_EQ(r.lo_array(), "{}");
}

// The robot's read loop over a model of the commands table: each turn reads batches of
// `limit` newest first (as db::kFetchCommandsSql does) until the budget is spent.
class ReadLoop : public ::testing::Test {
 protected:
  void commit(const Command& c) { table_[c.seq] = c; }
  void commit_invalid(std::int64_t from, std::int64_t to) {
    for (std::int64_t s = from; s <= to; ++s) commit(row(s, "moonwalk", 0.2));
  }

  std::vector<FetchedRow> fetch(int limit) const {
    std::vector<FetchedRow> out;
    for (auto it = table_.rbegin(); it != table_.rend() && static_cast<int>(out.size()) < limit;
         ++it) {
      if (it->first <= cursor_.floor()) break;
      bool handled = false;
      for (const SeqRange& r : cursor_.handled().ranges()) {
        handled = handled || (it->first >= r.lo && it->first <= r.hi);
      }
      if (!handled) out.push_back({it->second, ""});
    }
    return out;
  }

  void ack(std::int64_t seq, AckStatus status) {
    if (!table_.count(seq)) return;
    if (!acks_.emplace(seq, status).second) ++duplicate_acks_;  // ON CONFLICT DO NOTHING
  }

  // One turn of LowerDaemon::read_commands(); true when another turn is due at once.
  bool turn(int budget = 512) {
    while (true) {
      std::vector<FetchedRow> rows = fetch(kLimit);
      ++fetches_;
      BatchPlan plan = plan_batch(validator_, rows, cursor_.floor(), kNow);
      const bool more = cursor_.record_batch(rows, plan.execute.has_value(), kLimit);
      for (const PlannedAck& a : plan.acks) ack(a.seq, a.status);
      if (plan.superseded) {
        ++range_statements_;
        for (auto& [seq, c] : table_) {
          if (seq > plan.superseded->after_seq && seq < plan.superseded->below_seq) {
            if (!acks_.count(seq)) acks_.emplace(seq, AckStatus::kSuperseded);
          }
        }
      }
      if (plan.execute) {
        executed_.push_back(plan.execute->command.seq);
        ack(plan.execute->command.seq, AckStatus::kExecuted);
      }
      budget -= static_cast<int>(rows.size());
      if (!more || budget <= 0) return more;
    }
  }

  void expect_every_row_acked_once() {
    EXPECT_EQ(duplicate_acks_, 0);
    for (const auto& [seq, c] : table_) EXPECT_EQ(acks_.count(seq), 1u) << "seq " << seq;
  }

  static constexpr int kLimit = 64;
  const CommandValidator validator_ = unsigned_validator();
  std::map<std::int64_t, Command> table_;
  std::map<std::int64_t, AckStatus> acks_;
  CommandCursor cursor_{0};
  std::vector<std::int64_t> executed_;
  int duplicate_acks_ = 0;
  int fetches_ = 0;
  int range_statements_ = 0;
};

TEST_F(ReadLoop, ABacklogCostsOneFetchAndOneRangeBeforeTheNewestRuns) {
  for (std::int64_t s = 1; s <= 10000; ++s) commit(row(s, "forward", 0.2));
  commit(row(10001, "stop", 0.0));
  EXPECT_FALSE(turn());
  EXPECT_EQ(executed_, std::vector<std::int64_t>{10001});
  EXPECT_EQ(fetches_, 1);
  EXPECT_EQ(range_statements_, 1);
  EXPECT_EQ(acks_[1], AckStatus::kSuperseded);
  EXPECT_EQ(cursor_.floor(), 10001);
  expect_every_row_acked_once();
}

TEST_F(ReadLoop, AFullBatchWithoutAValidRowGoesOnToOlderOnesWithinTheBudget) {
  commit(row(1, "forward", 0.2));
  commit(row(2, "left", 0.2));  // the newest valid row, under 1000 invalid ones
  commit_invalid(3, 1002);
  EXPECT_TRUE(turn());  // 512 rows judged, more to read
  EXPECT_TRUE(executed_.empty());
  EXPECT_EQ(cursor_.floor(), 0);
  ASSERT_EQ(cursor_.handled().ranges().size(), 1u);
  EXPECT_EQ(cursor_.handled().ranges()[0].lo, 1002 - 512 + 1);
  EXPECT_EQ(cursor_.handled().ranges()[0].hi, 1002);
  EXPECT_FALSE(turn());
  EXPECT_EQ(executed_, std::vector<std::int64_t>{2});
  EXPECT_EQ(acks_[1], AckStatus::kSuperseded);
  EXPECT_EQ(acks_[500], AckStatus::kRejected);
  EXPECT_EQ(cursor_.floor(), 1002);
  EXPECT_TRUE(cursor_.handled().empty());
  expect_every_row_acked_once();
}

TEST_F(ReadLoop, RowsCommittedDuringABacklogAreReadFirst) {
  commit(row(1, "forward", 0.2));
  commit_invalid(2, 700);
  EXPECT_TRUE(turn());
  // While the robot is still reading older rows, 100 more arrive: more than a batch, with a
  // valid one at 750. It runs next, before any older row is read.
  commit_invalid(701, 749);
  commit(row(750, "backward", 0.2));
  commit_invalid(751, 800);
  EXPECT_FALSE(turn());
  EXPECT_EQ(executed_, std::vector<std::int64_t>{750});
  EXPECT_EQ(acks_[1], AckStatus::kSuperseded);    // never read
  EXPECT_EQ(acks_[100], AckStatus::kSuperseded);  // never read
  EXPECT_EQ(acks_[600], AckStatus::kRejected);    // read in the first turn
  EXPECT_EQ(acks_[760], AckStatus::kRejected);    // newer than 750
  expect_every_row_acked_once();
}

TEST_F(ReadLoop, AGapLeftAboveTheHandledRangeIsReadAndTheRangesMergeAgain) {
  commit_invalid(1, 300);
  EXPECT_TRUE(turn(64));     // 237..300 handled
  commit_invalid(301, 370);  // more than a batch: 307..370 next, leaving 301..306 between
  EXPECT_TRUE(turn(64));
  EXPECT_EQ(cursor_.handled().lo_array(), "{237,307}");
  EXPECT_EQ(cursor_.handled().hi_array(), "{300,370}");
  EXPECT_TRUE(turn(64));  // 301..306, then 179..236: one range again
  EXPECT_EQ(cursor_.handled().lo_array(), "{179}");
  EXPECT_EQ(cursor_.handled().hi_array(), "{370}");
  while (turn()) {
  }
  EXPECT_EQ(cursor_.floor(), 370);
  EXPECT_TRUE(executed_.empty());
  expect_every_row_acked_once();
}

}  // namespace
}  // namespace relay::lower

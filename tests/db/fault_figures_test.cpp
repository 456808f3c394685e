// What relay-db fault-report reads from a frame log and from relay-lower's log.
#include "relay/dbcli/fault_figures.hpp"

#include <gtest/gtest.h>

namespace relay::dbcli {
namespace {

LoggedFrame target(std::int64_t t_us, std::uint32_t node, std::int32_t rpm) {
  const auto v = static_cast<std::uint32_t>(rpm);
  return {t_us,
          0x200 + node,
          {0x0F, 0x00, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
           static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)}};
}

LoggedFrame heartbeat(std::int64_t t_us) {
  return {t_us, kMasterHeartbeatCobId, {0x05}};
}

TEST(FaultFigures, WheelsAreAtZeroWhenTheLastOfFourTargetsIs) {
  std::vector<LoggedFrame> frames;
  for (std::uint32_t n = 1; n <= 4; ++n) frames.push_back(target(1000, n, 300));
  frames.push_back(heartbeat(1500));
  for (std::uint32_t n = 1; n <= 3; ++n) frames.push_back(target(2000 + n, n, 0));
  frames.push_back(target(2500, 4, -1));  // still turning, backwards
  frames.push_back(target(2600, 4, 0));
  const WheelsZero z = wheels_zero_after(frames, 1800);
  EXPECT_TRUE(z.moving_at_after);
  ASSERT_TRUE(z.all_zero_us);
  EXPECT_EQ(*z.all_zero_us, 2600);
  // Already stopped at the moment asked about: zero at once.
  const WheelsZero later = wheels_zero_after(frames, 3000);
  EXPECT_FALSE(later.moving_at_after);
  EXPECT_EQ(later.all_zero_us, 3000);
  // A wheel that never stops: no time.
  frames.push_back(target(3400, 2, 50));
  EXPECT_FALSE(wheels_zero_after(frames, 3500).all_zero_us);
}

TEST(FaultFigures, TheLongestHeartbeatSilenceOverlappingTheWindowCounts) {
  const std::vector<LoggedFrame> frames{heartbeat(0),      heartbeat(100000), target(150000, 1, 5),
                                        heartbeat(350000), heartbeat(450000), heartbeat(900000)};
  // 100 ms -> 350 ms runs into the window [300 ms, 400 ms]; 450 -> 900 starts after it.
  EXPECT_EQ(max_gap_us(frames, kMasterHeartbeatCobId, 300000, 400000), 250000);
  EXPECT_EQ(max_gap_us(frames, kMasterHeartbeatCobId, 0, 1000000), 450000);
  EXPECT_FALSE(max_gap_us({heartbeat(5)}, kMasterHeartbeatCobId, 0, 10));
}

TEST(FaultFigures, ExecutionsAreCountedPerSeqAcrossEveryLog) {
  const std::vector<std::string> logs{
      "[2026-12-17 14:00:00.000] [debug] seq 41 executed: mode forward\n"
      "[2026-12-17 14:00:00.100] [debug] seq 42 executed: mode left\n"
      "[2026-12-17 14:00:00.200] [warning] seq 43 rejected: bad signature\n"
      "[2026-12-17 14:00:00.300] [debug] seq x executed: garbage\n",
      "[2026-12-17 14:00:01.000] [debug] seq 42 executed: mode left\n"};
  const auto counts = executions_in_logs(logs);
  EXPECT_EQ(counts.size(), 2u);
  EXPECT_EQ(counts.at(41), 1);
  EXPECT_EQ(counts.at(42), 2);
}

}  // namespace
}  // namespace relay::dbcli

// relay-db bench latency reads relay-sim-drive's frame log and finds, for each probe command,
// the first frame that carried its new wheel target.
#include "relay/dbcli/can_frame_log.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace relay::dbcli {
namespace {

class FrameLogFile : public ::testing::Test {
 protected:
  void TearDown() override { std::filesystem::remove(path_); }
  void write(const std::string& text) { std::ofstream(path_) << text; }
  std::filesystem::path path_ = std::filesystem::temp_directory_path() /
                                ("relay_frame_log_" + std::to_string(::getpid()) + ".csv");
};

TEST_F(FrameLogFile, ReadsEveryKindOfLine) {
  write(
      "host_time_us,cob_id,dlc,data\n"
      "1000,77F,1,05\n"
      "1010,201,6,0F00E8030000\n"
      "1020,601,8,2340600000030000\n"
      "1030,701,1,R\n"
      "1040,0,0,\n");
  const auto frames = read_can_frame_log(path_);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[0].host_time_us, 1000);
  EXPECT_EQ(frames[0].cob_id, 0x77Fu);
  EXPECT_EQ(frames[0].data, (std::vector<std::uint8_t>{0x05}));
  EXPECT_EQ(frames[1].data, (std::vector<std::uint8_t>{0x0F, 0x00, 0xE8, 0x03, 0x00, 0x00}));
  EXPECT_EQ(frames[2].cob_id, 0x601u);
  EXPECT_TRUE(frames[3].data.empty());  // remote frame
  EXPECT_TRUE(frames[4].data.empty());
}

TEST_F(FrameLogFile, MalformedLinesNameTheFileAndLine) {
  for (const std::string bad : {"12,201,6,0F00", "x,201,1,00", "12,XYZ,1,00",
                                "12,201,9,000000000000000000", "12,201,1,0G", "12,201,1"}) {
    write("host_time_us,cob_id,dlc,data\n1,77F,1,05\n" + bad + "\n");
    try {
      read_can_frame_log(path_);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path_.string() + ":3:"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(read_can_frame_log(path_.string() + ".missing"), std::runtime_error);
}

LoggedFrame rpdo1(std::int64_t t, std::uint32_t node, std::int32_t target) {
  const auto u = static_cast<std::uint32_t>(target);
  return {t,
          0x200 + node,
          {0x0F, 0x00, static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(u >> 8),
           static_cast<std::uint8_t>(u >> 16), static_cast<std::uint8_t>(u >> 24)}};
}

TEST(TargetBursts, EachNewSetOfTargetsIsOneBurstWhateverElseIsOnTheBus) {
  const std::vector<LoggedFrame> frames = {
      rpdo1(100, 1, 0),                     // enable with zero: not a new target
      rpdo1(101, 2, 0),                     //
      {105, 0x77F, {0x05}},                 // heartbeat
      rpdo1(200, 1, 1000),                  // command 1
      rpdo1(201, 2, 1000),                  //
      {250, 0x601, {0x40, 0x41, 0x60, 0}},  // SDO
      rpdo1(300, 1, 1000),                  // repeat: not a new target
      rpdo1(400, 1, -1000),                 // command 2
      rpdo1(401, 2, -1000),                 //
      rpdo1(500, 1, 0),                     // a stop: not a command's
      rpdo1(501, 2, 0),                     //
      rpdo1(600, 1, 1000),                  // command 3
      rpdo1(601, 2, 1000),                  //
  };
  const auto bursts = target_bursts(frames);
  ASSERT_EQ(bursts.size(), 3u);
  EXPECT_EQ(bursts[0].first_us, 200);
  EXPECT_EQ(bursts[1].first_us, 400);
  EXPECT_EQ(bursts[2].first_us, 600);
  for (const auto& b : bursts) EXPECT_EQ(b.frames, 2u);
}

TEST(TargetBursts, ABurstEndsWhereANodeComesAgainNotAtATimeGap) {
  // Stamped late and close together (a busy adapter process): still two commands.
  const std::vector<LoggedFrame> frames = {rpdo1(1000, 1, 5), rpdo1(1001, 2, 5), rpdo1(1002, 1, -5),
                                           rpdo1(1003, 2, -5)};
  const auto bursts = target_bursts(frames);
  ASSERT_EQ(bursts.size(), 2u);
  EXPECT_EQ(bursts[1].first_us, 1002);
}

// The backlog benchmark: a stop reaches the bus when every drive has had a zero target after
// its commit, and nothing may drive the wheels after that.
TEST(StopOnBus, AllDrivesZeroAfterTheCommitAndNothingNonzeroAfterIt) {
  const std::vector<LoggedFrame> frames = {
      rpdo1(100, 1, 0),   rpdo1(101, 2, 0),      // zeros before the commit do not count
      rpdo1(200, 1, 900), rpdo1(201, 2, 900),    // the newest of the backlog, before the stop
      rpdo1(300, 1, 0),   {305, 0x77F, {0x05}},  //
      rpdo1(310, 2, 0),                          // the stop has reached both drives here
      rpdo1(400, 1, 0),   rpdo1(401, 2, 0),      // its lease running out: zeros again
  };
  StopOnBus bus = stop_on_bus(frames, 150, 1000);
  ASSERT_TRUE(bus.all_zero_us.has_value());
  EXPECT_EQ(*bus.all_zero_us, 310);
  EXPECT_EQ(bus.nonzero_after, 0u);

  std::vector<LoggedFrame> overridden = frames;
  overridden.push_back(rpdo1(500, 1, 900));   // an older command driving again: unsafe
  overridden.push_back(rpdo1(1500, 1, 900));  // the next round's, after `until`
  EXPECT_EQ(stop_on_bus(overridden, 150, 1000).nonzero_after, 1u);

  EXPECT_FALSE(stop_on_bus(frames, 402, 1000).all_zero_us.has_value());
  EXPECT_FALSE(stop_on_bus({}, 0, 1000).all_zero_us.has_value());
}

}  // namespace
}  // namespace relay::dbcli

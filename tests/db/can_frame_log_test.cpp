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

TEST(TargetChanges, OnlyNewTargetsCountAndOtherFramesAreIgnored) {
  const std::vector<LoggedFrame> frames = {
      rpdo1(100, 1, 0),                     // enable with zero: not a change
      {105, 0x77F, {0x05}},                 // heartbeat
      rpdo1(200, 1, 1000),                  // new target
      rpdo1(201, 2, -1000),                 // same command, another wheel
      rpdo1(300, 1, 1000),                  // repeat: not a change
      {310, 0x601, {0x40, 0x41, 0x60, 0}},  // SDO
      rpdo1(400, 1, -1000),                 // new target
  };
  EXPECT_EQ(target_change_times_us(frames), (std::vector<std::int64_t>{200, 201, 400}));
}

TEST(TargetChanges, EachCommandGetsTheFirstChangeOfItsOwnBurst) {
  // Commands started at 100, 300 and 500; the second one's frames never appeared.
  const std::vector<std::int64_t> starts = {100, 300, 500};
  const std::vector<std::int64_t> changes = {150, 151, 152, 153, 560, 561};
  const auto matched = match_target_changes(starts, changes);
  ASSERT_EQ(matched.size(), 3u);
  EXPECT_EQ(matched[0], 150);
  EXPECT_FALSE(matched[1].has_value());
  EXPECT_EQ(matched[2], 560);
}

TEST(TargetChanges, NothingAfterTheLastStartIsNoMatch) {
  const auto matched = match_target_changes({100, 200}, {150});
  ASSERT_EQ(matched.size(), 2u);
  EXPECT_EQ(matched[0], 150);
  EXPECT_FALSE(matched[1].has_value());
}

}  // namespace
}  // namespace relay::dbcli

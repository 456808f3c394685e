#include "relay/can/can_frame.hpp"

#include <gtest/gtest.h>

namespace relay::can {
namespace {

TEST(CanFrameToString, StandardDataFrame) {
  CanFrame frame;
  frame.id = 0x601;
  frame.dlc = 8;
  frame.data = {0x2B, 0x40, 0x60, 0x00, 0x06, 0x00, 0x00, 0x00};
  EXPECT_EQ(to_string(frame), "0x601 [8] 2B 40 60 00 06 00 00 00");
}

TEST(CanFrameToString, ExtendedFrameIsMarkedAndZeroPadded) {
  CanFrame frame;
  frame.id = 0x601;
  frame.extended = true;
  frame.dlc = 1;
  frame.data[0] = 0xA5;
  EXPECT_EQ(to_string(frame), "0x00000601 EXT [1] A5");
}

TEST(CanFrameToString, RemoteFrameShowsNoData) {
  CanFrame frame;
  frame.id = 0x701;
  frame.remote = true;
  frame.dlc = 1;
  frame.data[0] = 0xFF;  // ignored: a remote frame carries no data
  EXPECT_EQ(to_string(frame), "0x701 [1] RTR");
}

TEST(CanFrameToString, EmptyAndInvalidDlcDoNotOverrun) {
  CanFrame frame;
  frame.id = 0x80;
  EXPECT_EQ(to_string(frame), "0x080 [0]");
  frame.dlc = 12;
  EXPECT_EQ(to_string(frame), "0x080 [12] 00 00 00 00 00 00 00 00");
}

}  // namespace
}  // namespace relay::can

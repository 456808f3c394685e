#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <cerrno>
#include <stdexcept>
#include <string>

#include "relay/can/socketcan_frame.hpp"
#include "relay/can/socketcan_transport.hpp"

namespace relay::can {
namespace {

using ::testing::HasSubstr;

CanFrame sdo_upload_request(std::uint8_t node) {
  CanFrame frame;
  frame.id = 0x600u + node;
  frame.dlc = 8;
  frame.data = {0x40, 0x41, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00};
  return frame;
}

TEST(SocketCanFrame, StandardDataFrameRoundTrip) {
  const CanFrame frame = sdo_upload_request(3);
  const ::can_frame kernel = to_socketcan_frame(frame);
  EXPECT_EQ(kernel.can_id, 0x603u);
  EXPECT_EQ(kernel.len, 8);
  EXPECT_EQ(kernel.data[0], 0x40);
  EXPECT_EQ(kernel.data[1], 0x41);
  const auto back = from_socketcan_frame(kernel);
  ASSERT_EQ(back.kind, SocketCanReceived::Kind::kFrame);
  EXPECT_EQ(back.frame, frame);
}

TEST(SocketCanFrame, ExtendedAndRemoteFlags) {
  CanFrame frame;
  frame.id = 0x1ABCDEF0;
  frame.extended = true;
  frame.remote = true;
  frame.dlc = 4;
  const ::can_frame kernel = to_socketcan_frame(frame);
  EXPECT_EQ(kernel.can_id, 0x1ABCDEF0u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  EXPECT_EQ(kernel.len, 4);
  EXPECT_EQ(kernel.data[0], 0);  // remote frames carry no data
  const auto back = from_socketcan_frame(kernel);
  ASSERT_EQ(back.kind, SocketCanReceived::Kind::kFrame);
  EXPECT_EQ(back.frame, frame);
}

TEST(SocketCanFrame, StandardIdIgnoresBitsAboveElevenOnReceive) {
  ::can_frame kernel{};
  kernel.can_id = 0x7FF;
  kernel.len = 0;
  const auto back = from_socketcan_frame(kernel);
  ASSERT_EQ(back.kind, SocketCanReceived::Kind::kFrame);
  EXPECT_EQ(back.frame.id, 0x7FFu);
  EXPECT_FALSE(back.frame.extended);
}

TEST(SocketCanFrame, ErrorFramesAreClassifiedAndDescribed) {
  ::can_frame kernel{};
  kernel.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL;
  kernel.len = CAN_ERR_DLC;
  kernel.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  const auto received = from_socketcan_frame(kernel);
  EXPECT_EQ(received.kind, SocketCanReceived::Kind::kErrorFrame);
  EXPECT_EQ(received.error_class, CAN_ERR_BUSOFF | CAN_ERR_CRTL);
  const std::string text = describe_error_frame(kernel);
  EXPECT_THAT(text, HasSubstr("bus-off"));
  EXPECT_THAT(text, HasSubstr("rx overflow"));
}

TEST(SocketCanFrame, OversizedLengthIsInvalid) {
  ::can_frame kernel{};
  kernel.can_id = 0x100;
  kernel.len = 9;
  EXPECT_EQ(from_socketcan_frame(kernel).kind, SocketCanReceived::Kind::kInvalid);
}

TEST(SocketCanFrame, OutOfRangeFramesAreRejectedOnSend) {
  CanFrame frame;
  frame.id = 0x800;
  EXPECT_THROW(to_socketcan_frame(frame), std::invalid_argument);
  frame.id = 0x20000000;
  frame.extended = true;
  EXPECT_THROW(to_socketcan_frame(frame), std::invalid_argument);
  frame.id = 1;
  frame.dlc = 9;
  EXPECT_THROW(to_socketcan_frame(frame), std::invalid_argument);
}

// What this kernel can do decides which clear message open() must produce.
bool kernel_has_socketcan() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd >= 0) {
    ::close(fd);
    return true;
  }
  return errno != EAFNOSUPPORT;
}

std::string open_error(const std::string& interface_name) {
  boost::asio::io_context io;
  SocketCanTransport transport(io, interface_name);
  try {
    transport.open([](const CanFrame&) {}, [](const std::error_code&, std::string_view) {});
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

TEST(SocketCanTransport, OpenFailsWithAClearMessage) {
  const std::string message = open_error("relaynocan0");
  if (!kernel_has_socketcan()) {
    EXPECT_EQ(message,
              "socketcan:relaynocan0: this kernel has no SocketCAN support (socket(PF_CAN): "
              "Address family not supported by protocol); load the can/can-raw modules or use "
              "an SLCAN adapter (--can slcan:/dev/ttyACM0)");
  } else {
    EXPECT_THAT(message, HasSubstr("socketcan:relaynocan0: no network interface named "
                                   "'relaynocan0' (SIOCGIFINDEX: No such device)"));
  }
}

TEST(SocketCanTransport, RejectsInterfaceNamesTheKernelCannotHold) {
  EXPECT_THAT(open_error(""), HasSubstr("interface name must be 1 to 15 characters"));
  EXPECT_THAT(open_error("a_very_long_interface_name"),
              HasSubstr("interface name must be 1 to 15 characters"));
}

TEST(SocketCanTransport, SendBeforeOpenIsALogicError) {
  boost::asio::io_context io;
  SocketCanTransport transport(io, "can0");
  EXPECT_EQ(transport.name(), "socketcan:can0");
  EXPECT_THROW(transport.send(sdo_upload_request(1)), std::logic_error);
}

}  // namespace
}  // namespace relay::can

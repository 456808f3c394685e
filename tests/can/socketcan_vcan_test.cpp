// SocketCanTransport against a real kernel CAN stack. This machine's kernel has none, so these
// tests skip here and run inside the vm_socketcan guest (tests/vm), where vcan0 exists and
// RELAY_REQUIRE_VCAN=1 turns a skip into a failure.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_frame_builders.hpp"
#include "relay/can/socketcan_transport.hpp"
#include "run_until.hpp"

namespace relay::can {
namespace {

using namespace std::chrono_literals;
using test::data_frame;
using test::remote_frame;
using ::testing::HasSubstr;

constexpr const char* kInterface = "vcan0";

bool vcan_available() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return ::if_nametoindex(kInterface) != 0;
}

class SocketCanVcanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (vcan_available()) return;
    if (std::getenv("RELAY_REQUIRE_VCAN") != nullptr) {
      FAIL() << "RELAY_REQUIRE_VCAN is set but " << kInterface << " is not usable";
    }
    GTEST_SKIP() << "needs SocketCAN and " << kInterface << " (runs in the vm_socketcan guest)";
  }

  template <typename Condition>
  bool run_until(Condition condition) {
    return relay::test::run_until(io_, condition);
  }

  void open(SocketCanTransport& transport, std::vector<CanFrame>& received) {
    transport.open(
        [&received](const CanFrame& frame) { received.push_back(frame); },
        [this](const std::error_code&, std::string_view what) { errors_.emplace_back(what); });
  }

  // Two transports on the interface, open, each recording what it hears.
  struct SenderAndReceiver {
    explicit SenderAndReceiver(SocketCanVcanTest& test)
        : sender(test.io_, kInterface), receiver(test.io_, kInterface) {
      test.open(sender, at_sender);
      test.open(receiver, at_receiver);
    }
    SocketCanTransport sender;
    SocketCanTransport receiver;
    std::vector<CanFrame> at_sender;
    std::vector<CanFrame> at_receiver;
  };

  boost::asio::io_context io_;
  std::vector<std::string> errors_;
};

TEST_F(SocketCanVcanTest, FramesCrossTheKernelUnchangedAndInOrder) {
  SenderAndReceiver bus(*this);
  const std::vector<CanFrame> sent = {
      data_frame(0x601, {0x40, 0x41, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}),
      data_frame(0x000, {0x01, 0x00}),
      data_frame(0x7FF, {}),
      data_frame(0x1FFFFFFF, {0xDE, 0xAD}, true),
      remote_frame(0x1ABCDEF, 3, true),
  };
  for (const auto& frame : sent) bus.sender.send(frame);
  ASSERT_TRUE(run_until([&] { return bus.at_receiver.size() == sent.size(); }));
  EXPECT_EQ(bus.at_receiver, sent);
  // CAN_RAW_RECV_OWN_MSGS is off: a transport never hears its own frames.
  EXPECT_TRUE(bus.at_sender.empty());
  EXPECT_TRUE(errors_.empty());
}

TEST_F(SocketCanVcanTest, CloseStillSendsTheQueuedFrames) {
  // A shutdown queues zero velocities and closes at once: none of them may be lost.
  SenderAndReceiver bus(*this);
  const std::vector<CanFrame> sent = {
      data_frame(0x201, {0x00, 0x00}), data_frame(0x202, {0x00, 0x00}),
      data_frame(0x203, {0x00, 0x00}), data_frame(0x204, {0x00, 0x00})};
  for (const auto& frame : sent) bus.sender.send(frame);
  bus.sender.close();
  ASSERT_TRUE(run_until([&] { return bus.at_receiver.size() == sent.size(); }))
      << bus.at_receiver.size() << " of " << sent.size() << " frames arrived";
  EXPECT_EQ(bus.at_receiver, sent);
}

TEST_F(SocketCanVcanTest, MissingInterfaceHasItsOwnMessage) {
  SocketCanTransport transport(io_, "vcan9");
  std::vector<CanFrame> received;
  try {
    open(transport, received);
    FAIL() << "open succeeded";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("socketcan:vcan9: no network interface named 'vcan9' "
                                        "(SIOCGIFINDEX: No such device)"));
  }
}

TEST_F(SocketCanVcanTest, CloseStopsTheTransport) {
  SocketCanTransport transport(io_, kInterface);
  std::vector<CanFrame> received;
  open(transport, received);
  EXPECT_THROW(open(transport, received), std::logic_error);
  transport.close();
  EXPECT_THROW(transport.send(data_frame(0x601, {0x01})), std::logic_error);
}

}  // namespace
}  // namespace relay::can

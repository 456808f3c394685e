#include "relay/can/transport_factory.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

namespace relay::can {
namespace {

using ::testing::HasSubstr;

TEST(TransportUri, SocketCan) {
  const auto uri = parse_transport_uri("socketcan:vcan0");
  EXPECT_EQ(uri.kind, TransportUri::Kind::kSocketCan);
  EXPECT_EQ(uri.device, "vcan0");
}

TEST(TransportUri, SlcanWithDefaultAndExplicitBitrates) {
  const auto plain = parse_transport_uri("slcan:/dev/ttyACM0");
  EXPECT_EQ(plain.kind, TransportUri::Kind::kSlcan);
  EXPECT_EQ(plain.device, "/dev/ttyACM0");
  EXPECT_EQ(plain.bitrate_bps, 500'000u);
  EXPECT_EQ(parse_transport_uri("slcan:/dev/ttyUSB1@250000").bitrate_bps, 250'000u);
  EXPECT_EQ(parse_transport_uri("slcan:/dev/ttyUSB1@125k").bitrate_bps, 125'000u);
  EXPECT_EQ(parse_transport_uri("slcan:/dev/ttyUSB1@1M").bitrate_bps, 1'000'000u);
  EXPECT_TRUE(plain.adapter_replies);
}

TEST(TransportUri, SlcanSilentAdapterOption) {
  const auto silent = parse_transport_uri("slcan:/dev/ttyACM0@250k?replies=off");
  EXPECT_EQ(silent.device, "/dev/ttyACM0");
  EXPECT_EQ(silent.bitrate_bps, 250'000u);
  EXPECT_FALSE(silent.adapter_replies);
  EXPECT_TRUE(parse_transport_uri("slcan:/dev/ttyACM0?replies=on").adapter_replies);
  EXPECT_FALSE(parse_transport_uri("slcan:/dev/ttyACM0?replies=off").adapter_replies);
}

class BadUri : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(BadUri, IsRejectedWithTheReason) {
  const auto& [uri, reason] = GetParam();
  try {
    parse_transport_uri(uri);
    FAIL() << uri << " was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), HasSubstr(std::string("bad CAN URI '") + uri + "'"));
    EXPECT_THAT(error.what(), HasSubstr(reason));
    EXPECT_THAT(error.what(), HasSubstr("expected socketcan:<interface> or slcan:<device>"));
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryClass, BadUri,
    ::testing::Values(std::pair{"can0", "missing scheme"}, std::pair{"", "missing scheme"},
                      std::pair{"pcan:usb0", "unknown scheme 'pcan'"},
                      std::pair{"socketcan:", "missing interface name"},
                      std::pair{"socketcan:abcdefghijklmnop", "longer than 15"},
                      std::pair{"socketcan:can0@500000", "may not contain"},
                      std::pair{"slcan:", "missing serial device"},
                      std::pair{"slcan:@500000", "missing serial device"},
                      std::pair{"slcan:/dev/ttyACM0@fast", "'fast' is not a number"},
                      std::pair{"slcan:/dev/ttyACM0@", "is not a number"},
                      std::pair{"slcan:/dev/ttyACM0@83333", "83333 is not one of"},
                      std::pair{"slcan:/dev/ttyACM0@9999999M", "is not one of"},
                      std::pair{"slcan:/dev/ttyACM0?acks=0", "unknown option 'acks=0'"}));

TEST(MakeTransport, BuildsTheNamedTransportWithoutOpeningIt) {
  boost::asio::io_context io;
  EXPECT_EQ(make_transport("socketcan:can1", io)->name(), "socketcan:can1");
  EXPECT_EQ(make_transport("slcan:/dev/ttyACM0", io)->name(), "slcan:/dev/ttyACM0@500000");
  EXPECT_EQ(make_transport("slcan:/dev/ttyACM0@1M", io)->name(), "slcan:/dev/ttyACM0@1000000");
  EXPECT_THROW(make_transport("bogus", io), std::invalid_argument);
}

}  // namespace
}  // namespace relay::can

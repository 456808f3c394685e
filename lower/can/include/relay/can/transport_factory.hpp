#pragma once

#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "relay/can/can_transport.hpp"

namespace relay::can {

// A parsed --can URI:
//   socketcan:<interface>                  socketcan:can0, socketcan:vcan0
//   slcan:<device>[@<bitrate>]             slcan:/dev/ttyACM0, slcan:/dev/ttyACM0@250000,
//                                          bitrate also as 250k / 1M; default 500000
//   slcan:<device>[@<bitrate>]?replies=off  adapter firmware that answers nothing (see
//                                          SlcanOptions::adapter_replies)
struct TransportUri {
  enum class Kind : std::uint8_t { kSocketCan, kSlcan };
  Kind kind = Kind::kSocketCan;
  std::string device;                   // interface name or serial device path
  std::uint32_t bitrate_bps = 500'000;  // slcan only
  bool adapter_replies = true;          // slcan only
};

// Throws std::invalid_argument with the offending URI and the accepted forms.
TransportUri parse_transport_uri(std::string_view uri);

// Constructs (does not open) the transport the URI names.
std::unique_ptr<CanTransport> make_transport(std::string_view uri, boost::asio::io_context& io);

}  // namespace relay::can

#include "relay/can/transport_factory.hpp"

#include <charconv>
#include <stdexcept>

#include "relay/can/slcan_codec.hpp"
#include "relay/can/slcan_transport.hpp"
#include "relay/can/socketcan_transport.hpp"

namespace relay::can {
namespace {

constexpr std::string_view kAcceptedForms =
    "expected socketcan:<interface> or slcan:<device>[@<bitrate>][?replies=off], e.g. "
    "socketcan:can0 or slcan:/dev/ttyACM0@500000";

[[noreturn]] void reject(std::string_view uri, const std::string& why) {
  throw std::invalid_argument("bad CAN URI '" + std::string(uri) + "': " + why + "; " +
                              std::string(kAcceptedForms));
}

std::uint32_t parse_bitrate(std::string_view uri, std::string_view text) {
  std::uint32_t multiplier = 1;
  if (!text.empty() && (text.back() == 'k' || text.back() == 'K')) {
    multiplier = 1'000;
    text.remove_suffix(1);
  } else if (!text.empty() && text.back() == 'M') {
    multiplier = 1'000'000;
    text.remove_suffix(1);
  }
  std::uint32_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
    reject(uri, "bitrate '" + std::string(text) + "' is not a number");
  }
  const std::uint64_t bitrate = static_cast<std::uint64_t>(value) * multiplier;
  if (bitrate > UINT32_MAX || !slcan::bitrate_index(static_cast<std::uint32_t>(bitrate))) {
    reject(uri, "bitrate " + std::to_string(bitrate) +
                    " is not one of 10k,20k,50k,100k,125k,250k,500k,800k,1M");
  }
  return static_cast<std::uint32_t>(bitrate);
}

}  // namespace

TransportUri parse_transport_uri(std::string_view uri) {
  const auto colon = uri.find(':');
  if (colon == std::string_view::npos) reject(uri, "missing scheme");
  const std::string_view scheme = uri.substr(0, colon);
  const std::string_view rest = uri.substr(colon + 1);

  TransportUri parsed;
  if (scheme == "socketcan") {
    parsed.kind = TransportUri::Kind::kSocketCan;
    if (rest.empty()) reject(uri, "missing interface name");
    if (rest.size() > 15) reject(uri, "interface name longer than 15 characters");
    if (rest.find_first_of("/@ ") != std::string_view::npos) {
      reject(uri, "interface name may not contain '/', '@' or spaces");
    }
    parsed.device = std::string(rest);
    return parsed;
  }
  if (scheme == "slcan") {
    parsed.kind = TransportUri::Kind::kSlcan;
    std::string_view location = rest;
    if (const auto question = rest.find('?'); question != std::string_view::npos) {
      location = rest.substr(0, question);
      const std::string_view option = rest.substr(question + 1);
      if (option == "replies=off") {
        parsed.adapter_replies = false;
      } else if (option != "replies=on") {
        reject(uri, "unknown option '" + std::string(option) + "' (only replies=on|off)");
      }
    }
    const auto at = location.rfind('@');
    const std::string_view device = location.substr(0, at);
    if (device.empty()) reject(uri, "missing serial device");
    if (at != std::string_view::npos) {
      parsed.bitrate_bps = parse_bitrate(uri, location.substr(at + 1));
    }
    parsed.device = std::string(device);
    return parsed;
  }
  reject(uri, "unknown scheme '" + std::string(scheme) + "'");
}

std::unique_ptr<CanTransport> make_transport(std::string_view uri, boost::asio::io_context& io) {
  const TransportUri parsed = parse_transport_uri(uri);
  if (parsed.kind == TransportUri::Kind::kSocketCan) {
    return std::make_unique<SocketCanTransport>(io, parsed.device);
  }
  SlcanOptions options;
  options.bitrate_bps = parsed.bitrate_bps;
  options.adapter_replies = parsed.adapter_replies;
  return std::make_unique<SlcanTransport>(io, parsed.device, options);
}

}  // namespace relay::can

#include "relay/sim_drive/sim_drive_options.hpp"

#include <charconv>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

namespace relay::sim_drive {
namespace {

[[noreturn]] void fail(std::string_view text, std::string_view expected) {
  throw std::invalid_argument("\"" + std::string(text) + "\": expected " + std::string(expected));
}

std::uint64_t parse_unsigned(std::string_view text, int base, std::uint64_t max,
                             std::string_view whole, std::string_view expected) {
  if (base == 16 && (text.starts_with("0x") || text.starts_with("0X"))) text.remove_prefix(2);
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, base);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value > max) {
    fail(whole, expected);
  }
  return value;
}

std::uint8_t parse_node(std::string_view text, std::string_view whole, std::string_view expected) {
  const auto node = parse_unsigned(text, 10, 127, whole, expected);
  if (node == 0) fail(whole, expected);
  return static_cast<std::uint8_t>(node);
}

std::chrono::milliseconds parse_seconds(std::string_view text, std::string_view whole,
                                        std::string_view expected) {
  // from_chars for double is in libstdc++ 11+, which Debian 12 ships.
  double seconds = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), seconds);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() ||
      !std::isfinite(seconds) || seconds < 0.0 || seconds > 86400.0) {
    fail(whole, expected);
  }
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::llround(seconds * 1000.0)));
}

}  // namespace

std::vector<std::uint8_t> parse_node_list(std::string_view text) {
  constexpr std::string_view kExpected = "comma-separated node ids 1..127, e.g. 1,2,3,4";
  std::vector<std::uint8_t> nodes;
  std::set<std::uint8_t> seen;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::uint8_t node = parse_node(item, text, kExpected);
    if (!seen.insert(node).second) fail(text, "each node id once");
    nodes.push_back(node);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return nodes;
}

EmcyFaultSpec parse_emcy_fault(std::string_view text) {
  constexpr std::string_view kExpected = "NODE:CODE@SECONDS with CODE in hex, e.g. 2:0x2310@1.5";
  const std::size_t colon = text.find(':');
  const std::size_t at = text.find('@');
  if (colon == std::string_view::npos || at == std::string_view::npos || at < colon) {
    fail(text, kExpected);
  }
  EmcyFaultSpec spec;
  spec.node_id = parse_node(text.substr(0, colon), text, kExpected);
  spec.error_code = static_cast<std::uint16_t>(
      parse_unsigned(text.substr(colon + 1, at - colon - 1), 16, 0xFFFF, text, kExpected));
  if (spec.error_code == 0) fail(text, "a non-zero error code (0x0000 means \"no error\")");
  spec.at = parse_seconds(text.substr(at + 1), text, kExpected);
  return spec;
}

SilentSpec parse_silent(std::string_view text) {
  constexpr std::string_view kExpected = "NODE@SECONDS, e.g. 3@2";
  const std::size_t at = text.find('@');
  if (at == std::string_view::npos) fail(text, kExpected);
  SilentSpec spec;
  spec.node_id = parse_node(text.substr(0, at), text, kExpected);
  spec.at = parse_seconds(text.substr(at + 1), text, kExpected);
  return spec;
}

SdoAbortSpec parse_sdo_abort(std::string_view text) {
  constexpr std::string_view kExpected = "NODE:INDEX:SUB:CODE (hex), e.g. 1:6060:0:06090030";
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t colon = text.find(':', start);
    parts.push_back(text.substr(start, colon == std::string_view::npos ? colon : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  if (parts.size() != 4) fail(text, kExpected);
  SdoAbortSpec spec;
  spec.node_id = parse_node(parts[0], text, kExpected);
  spec.index = static_cast<std::uint16_t>(parse_unsigned(parts[1], 16, 0xFFFF, text, kExpected));
  spec.subindex = static_cast<std::uint8_t>(parse_unsigned(parts[2], 16, 0xFF, text, kExpected));
  spec.abort_code =
      static_cast<std::uint32_t>(parse_unsigned(parts[3], 16, 0xFFFFFFFF, text, kExpected));
  if (spec.abort_code == 0) fail(text, "a non-zero abort code");
  return spec;
}

}  // namespace relay::sim_drive

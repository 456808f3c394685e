// The SLCAN codec on arbitrary lines, in both directions.
//
// Input: the whole input is one line (terminator included or not). It is decoded as a received
// frame in every timestamp mode, as an adapter reply ended by '\r' and by BEL, and as a host
// command. Whatever decodes must encode back to the same line (hex case aside) and decode again
// to the same value; whatever does not must say where, inside the line.

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "relay/can/slcan_codec.hpp"
#include "relay/fuzz/check.hpp"

namespace slcan = relay::can::slcan;
using relay::can::CanFrame;

namespace {

// The canonical spelling of a line: the command letter as it is, hex digits in upper case.
std::string upper(std::string_view text) {
  std::string out(text);
  if (out.empty()) return out;
  std::transform(out.begin() + 1, out.end(), out.begin() + 1,
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return out;
}

std::string_view without_cr(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

// The frame is one the adapter could carry, and its line is the canonical spelling of `text`.
void check_frame_round_trip(const slcan::DecodedFrame& decoded, std::string_view text) {
  const CanFrame& frame = decoded.frame;
  RELAY_FUZZ_CHECK(slcan::is_encodable(frame));
  RELAY_FUZZ_CHECK(frame.dlc <= 8);
  if (frame.remote) {
    for (const std::uint8_t byte : frame.data) RELAY_FUZZ_CHECK(byte == 0);
  }
  const std::string line = decoded.timestamp_ms ? slcan::encode_frame(frame, *decoded.timestamp_ms)
                                                : slcan::encode_frame(frame);
  RELAY_FUZZ_CHECK(line.size() <= slcan::kMaxLineLength + 1);
  RELAY_FUZZ_CHECK(line == upper(without_cr(text)) + "\r");
  const auto again = slcan::decode_frame(line);
  RELAY_FUZZ_CHECK(again.has_value());
  RELAY_FUZZ_CHECK(again->frame == frame);
  RELAY_FUZZ_CHECK(again->timestamp_ms == decoded.timestamp_ms);
}

template <typename T>
void check_error_position(const relay::Expected<T, slcan::SlcanError>& result,
                          std::string_view text) {
  if (result) return;
  // One of the named classes, never a value cast into the enum.
  RELAY_FUZZ_CHECK(slcan::to_string(result.error().code) != "unknown decode error");
  RELAY_FUZZ_CHECK(result.error().offset <= std::max(text.size(), slcan::kMaxLineLength));
  RELAY_FUZZ_CHECK(!slcan::describe(result.error(), text).empty());
}

void check_decode_frame(std::string_view text) {
  for (const auto mode : {slcan::TimestampMode::kAuto, slcan::TimestampMode::kAbsent,
                          slcan::TimestampMode::kRequired}) {
    const auto decoded = slcan::decode_frame(text, mode);
    check_error_position(decoded, text);
    if (!decoded) continue;
    if (mode == slcan::TimestampMode::kAbsent) RELAY_FUZZ_CHECK(!decoded->timestamp_ms);
    if (mode == slcan::TimestampMode::kRequired) RELAY_FUZZ_CHECK(decoded->timestamp_ms);
    check_frame_round_trip(*decoded, text);
  }
}

void check_reply(const slcan::Line& line) {
  using Kind = slcan::AdapterReply::Kind;
  const auto reply = slcan::parse_adapter_reply(line);
  check_error_position(reply, line.text);
  if (line.too_long) RELAY_FUZZ_CHECK(!reply.has_value());
  if (!reply) return;
  // A BEL is an error and only an error: never an acknowledgement or a frame.
  RELAY_FUZZ_CHECK((line.terminator == slcan::kError) == (reply->kind == Kind::kError));
  switch (reply->kind) {
    case Kind::kOk:
    case Kind::kError:
      RELAY_FUZZ_CHECK(line.text.empty());
      break;
    case Kind::kTransmitAck:
      RELAY_FUZZ_CHECK(line.text == "z" || line.text == "Z");
      break;
    case Kind::kVersion:
    case Kind::kSerialNumber:
      RELAY_FUZZ_CHECK(reply->text.size() == 4);
      RELAY_FUZZ_CHECK(reply->text == std::string_view(line.text).substr(1));
      break;
    case Kind::kStatusFlags:
      RELAY_FUZZ_CHECK(slcan::status_flags_reply(reply->status_flags) == upper(line.text) + "\r");
      break;
    case Kind::kFrame:
      check_frame_round_trip(reply->frame, line.text);
      break;
  }
}

void check_command(std::string_view text) {
  using Kind = slcan::AdapterCommand::Kind;
  const auto command = slcan::parse_adapter_command(text);
  check_error_position(command, text);
  if (!command) return;
  const std::string_view body = without_cr(text);
  switch (command->kind) {
    case Kind::kSetBitrate:
      RELAY_FUZZ_CHECK(slcan::bitrate_command(command->bitrate_bps) == std::string(body) + "\r");
      break;
    case Kind::kTimestamps:
      RELAY_FUZZ_CHECK(slcan::timestamps_command(command->timestamps_enabled) ==
                       std::string(body) + "\r");
      break;
    case Kind::kTransmit: {
      // Hosts never send timestamps, so the line is exactly the frame.
      const std::string line = slcan::encode_frame(command->frame);
      RELAY_FUZZ_CHECK(line == upper(body) + "\r");
      const auto again = slcan::parse_adapter_command(line);
      RELAY_FUZZ_CHECK(again.has_value() && again->kind == Kind::kTransmit);
      RELAY_FUZZ_CHECK(again->frame == command->frame);
      break;
    }
    default:
      RELAY_FUZZ_CHECK(body.size() == 1);
      break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  check_decode_frame(text);
  check_command(text);

  // As the splitter would have delivered it: up to kMaxLineLength characters, no terminators.
  const std::string_view body = without_cr(text);
  if (body.find_first_of("\r\a") == std::string_view::npos) {
    const bool too_long = body.size() > slcan::kMaxLineLength;
    const std::string cut(body.substr(0, slcan::kMaxLineLength));
    check_reply(slcan::Line{cut, slcan::kOk, too_long});
    check_reply(slcan::Line{cut, slcan::kError, too_long});
  }

  // The encoders on a frame made of the input: encodable ones round-trip, the others throw.
  CanFrame frame;
  std::size_t i = 0;
  const auto byte = [&]() -> std::uint8_t { return i < size ? data[i++] : 0; };
  frame.extended = (byte() & 1) != 0;
  frame.remote = (byte() & 1) != 0;
  frame.dlc = byte();
  for (int shift = 0; shift < 32; shift += 8)
    frame.id |= static_cast<std::uint32_t>(byte()) << shift;
  if ((frame.dlc & 0x80) == 0) frame.dlc &= 0x0F;  // mostly 0..15, sometimes anything
  frame.id &= frame.extended ? 0x3FFFFFFF : 0xFFF;
  for (auto& b : frame.data) b = frame.remote ? 0 : byte();
  const std::uint16_t timestamp = static_cast<std::uint16_t>(byte() | (byte() << 8));
  if (!slcan::is_encodable(frame)) {
    bool threw = false;
    try {
      (void)slcan::encode_frame(frame);
    } catch (const std::invalid_argument&) {
      threw = true;
    }
    RELAY_FUZZ_CHECK(threw);
    return 0;
  }
  CanFrame expected = frame;
  for (std::size_t k = expected.remote ? 0 : expected.dlc; k < expected.data.size(); ++k) {
    expected.data[k] = 0;  // bytes past the dlc are not on the wire
  }
  for (const bool stamped : {false, true}) {
    const std::string line =
        stamped ? slcan::encode_frame(frame, timestamp) : slcan::encode_frame(frame);
    const auto decoded = slcan::decode_frame(line);
    RELAY_FUZZ_CHECK(decoded.has_value());
    RELAY_FUZZ_CHECK(decoded->frame == expected);
    RELAY_FUZZ_CHECK(decoded->timestamp_ms.has_value() == stamped);
    if (stamped) RELAY_FUZZ_CHECK(*decoded->timestamp_ms == timestamp);
    slcan::LineSplitter splitter;
    const auto lines = splitter.feed(line);
    RELAY_FUZZ_CHECK(lines.size() == 1 && !lines[0].too_long);
    const auto reply = slcan::parse_adapter_reply(lines[0]);
    RELAY_FUZZ_CHECK(reply.has_value() && reply->kind == slcan::AdapterReply::Kind::kFrame);
    RELAY_FUZZ_CHECK(reply->frame.frame == expected);
    if (!stamped) {
      const auto command = slcan::parse_adapter_command(line);
      RELAY_FUZZ_CHECK(command.has_value() && command->frame == expected);
    }
  }
  return 0;
}

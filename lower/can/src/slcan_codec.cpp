#include "relay/can/slcan_codec.hpp"

#include <algorithm>
#include <stdexcept>

namespace relay::can::slcan {
namespace {

constexpr char kHexDigits[] = "0123456789ABCDEF";

// -1 when c is not a hex digit.
int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Parses line[offset, offset+digits) as hex; on failure error_offset is the bad character.
bool parse_hex(std::string_view line, std::size_t offset, std::size_t digits, std::uint32_t& out,
               std::size_t& error_offset) {
  std::uint32_t value = 0;
  for (std::size_t i = offset; i < offset + digits; ++i) {
    const int v = hex_value(line[i]);
    if (v < 0) {
      error_offset = i;
      return false;
    }
    value = (value << 4) | static_cast<std::uint32_t>(v);
  }
  out = value;
  return true;
}

void append_hex(std::string& out, std::uint32_t value, std::size_t digits) {
  for (std::size_t i = digits; i-- > 0;) out.push_back(kHexDigits[(value >> (4 * i)) & 0xF]);
}

std::string_view strip_cr(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

Unexpected<SlcanError> failure(DecodeError code, std::size_t offset) {
  return Unexpected(SlcanError{code, offset});
}

// Shared by host-side frame decoding and adapter-side transmit commands.
Expected<DecodedFrame, SlcanError> decode_frame_body(std::string_view line, TimestampMode mode) {
  if (line.empty()) return failure(DecodeError::kEmptyLine, 0);

  DecodedFrame decoded;
  CanFrame& frame = decoded.frame;
  switch (line[0]) {
    case 't':
      break;
    case 'T':
      frame.extended = true;
      break;
    case 'r':
      frame.remote = true;
      break;
    case 'R':
      frame.extended = true;
      frame.remote = true;
      break;
    default:
      return failure(DecodeError::kUnknownCommand, 0);
  }

  const std::size_t id_digits = frame.extended ? 8 : 3;
  const std::size_t dlc_offset = 1 + id_digits;
  if (line.size() < dlc_offset + 1) {
    return failure(DecodeError::kLengthMismatch, line.size());
  }

  std::size_t bad = 0;
  std::uint32_t id = 0;
  if (!parse_hex(line, 1, id_digits, id, bad)) return failure(DecodeError::kBadHex, bad);
  if (id > (frame.extended ? CanFrame::kMaxExtendedId : CanFrame::kMaxStandardId)) {
    return failure(DecodeError::kIdOutOfRange, 1);
  }
  frame.id = id;

  std::uint32_t dlc = 0;
  if (!parse_hex(line, dlc_offset, 1, dlc, bad)) return failure(DecodeError::kBadHex, bad);
  if (dlc > 8) return failure(DecodeError::kDlcTooLarge, dlc_offset);
  frame.dlc = static_cast<std::uint8_t>(dlc);

  const std::size_t data_offset = dlc_offset + 1;
  const std::size_t data_digits = frame.remote ? 0 : 2 * dlc;
  const std::size_t frame_length = data_offset + data_digits;
  const bool has_timestamp = line.size() == frame_length + 4;
  const bool length_ok = (line.size() == frame_length && mode != TimestampMode::kRequired) ||
                         (has_timestamp && mode != TimestampMode::kAbsent);
  if (!length_ok) {
    // Point at the first character that should not be there, or at the end if some are missing.
    return failure(DecodeError::kLengthMismatch, std::min(line.size(), frame_length));
  }

  for (std::size_t i = 0; i < data_digits / 2; ++i) {
    std::uint32_t byte = 0;
    if (!parse_hex(line, data_offset + 2 * i, 2, byte, bad)) {
      return failure(DecodeError::kBadHex, bad);
    }
    frame.data[i] = static_cast<std::uint8_t>(byte);
  }
  if (has_timestamp) {
    std::uint32_t timestamp = 0;
    if (!parse_hex(line, frame_length, 4, timestamp, bad)) {
      return failure(DecodeError::kBadHex, bad);
    }
    decoded.timestamp_ms = static_cast<std::uint16_t>(timestamp);
  }

  return decoded;
}

}  // namespace

std::string_view to_string(DecodeError error) {
  switch (error) {
    case DecodeError::kEmptyLine:
      return "empty line";
    case DecodeError::kUnknownCommand:
      return "unknown command";
    case DecodeError::kBadHex:
      return "bad hex digit";
    case DecodeError::kIdOutOfRange:
      return "identifier out of range";
    case DecodeError::kDlcTooLarge:
      return "dlc greater than 8";
    case DecodeError::kLengthMismatch:
      return "line length does not match dlc";
    case DecodeError::kBadArgument:
      return "bad command argument";
    case DecodeError::kLineTooLong:
      return "line too long";
  }
  return "unknown decode error";
}

std::string describe(const SlcanError& error, std::string_view line) {
  std::string printable;
  for (const char c : line) {
    if (c == '\r') {
      printable += "\\r";
    } else if (c == '\a') {
      printable += "\\a";
    } else if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7E) {
      printable += "\\x";
      append_hex(printable, static_cast<unsigned char>(c), 2);
    } else {
      printable.push_back(c);
    }
  }
  return std::string(to_string(error.code)) + " at offset " + std::to_string(error.offset) +
         " in line \"" + printable + "\"";
}

std::optional<std::uint8_t> bitrate_index(std::uint32_t bitrate_bps) {
  const auto it = std::find(kBitratesBps.begin(), kBitratesBps.end(), bitrate_bps);
  if (it == kBitratesBps.end()) return std::nullopt;
  return static_cast<std::uint8_t>(it - kBitratesBps.begin());
}

bool is_encodable(const CanFrame& frame) {
  const std::uint32_t max_id = frame.extended ? CanFrame::kMaxExtendedId : CanFrame::kMaxStandardId;
  return frame.id <= max_id && frame.dlc <= 8;
}

std::string encode_frame(const CanFrame& frame) {
  if (!is_encodable(frame)) {
    throw std::invalid_argument("slcan: cannot encode frame " + to_string(frame) +
                                ": identifier or dlc out of range");
  }
  std::string line;
  line.reserve(kMaxLineLength + 1);
  line.push_back(frame.remote ? (frame.extended ? 'R' : 'r') : (frame.extended ? 'T' : 't'));
  append_hex(line, frame.id, frame.extended ? 8 : 3);
  append_hex(line, frame.dlc, 1);
  if (!frame.remote) {
    for (std::size_t i = 0; i < frame.dlc; ++i) append_hex(line, frame.data[i], 2);
  }
  line.push_back('\r');
  return line;
}

std::string encode_frame(const CanFrame& frame, std::uint16_t timestamp_ms) {
  std::string line = encode_frame(frame);
  line.pop_back();
  append_hex(line, timestamp_ms, 4);
  line.push_back('\r');
  return line;
}

Expected<DecodedFrame, SlcanError> decode_frame(std::string_view line, TimestampMode mode) {
  return decode_frame_body(strip_cr(line), mode);
}

std::string bitrate_command(std::uint32_t bitrate_bps) {
  const auto index = bitrate_index(bitrate_bps);
  if (!index) {
    throw std::invalid_argument("slcan: bitrate " + std::to_string(bitrate_bps) +
                                " bit/s is not one of 10k,20k,50k,100k,125k,250k,500k,800k,1M");
  }
  return std::string{'S', static_cast<char>('0' + *index), '\r'};
}

std::string_view timestamps_command(bool enabled) {
  return enabled ? "Z1\r" : "Z0\r";
}

std::string_view transmit_ack_reply(bool extended) {
  return extended ? "Z\r" : "z\r";
}

std::string version_reply(std::uint8_t hardware, std::uint8_t software) {
  std::string line = "V";
  append_hex(line, hardware, 2);
  append_hex(line, software, 2);
  line.push_back('\r');
  return line;
}

std::string serial_number_reply(std::string_view serial) {
  std::string line;
  line.reserve(serial.size() + 2);
  line.push_back('N');
  line.append(serial);
  line.push_back('\r');
  return line;
}

std::string status_flags_reply(std::uint8_t flags) {
  std::string line = "F";
  append_hex(line, flags, 2);
  line.push_back('\r');
  return line;
}

std::vector<Line> LineSplitter::feed(std::string_view bytes) {
  std::vector<Line> lines;
  for (const char c : bytes) {
    if (c == '\r' || c == '\a') {
      lines.push_back(Line{std::move(pending_), c, overflowed_});
      pending_.clear();
      overflowed_ = false;
    } else if (pending_.size() < kMaxLineLength) {
      pending_.push_back(c);
    } else {
      overflowed_ = true;
    }
  }
  return lines;
}

void LineSplitter::reset() {
  pending_.clear();
  overflowed_ = false;
}

Expected<AdapterReply, SlcanError> parse_adapter_reply(const Line& line, TimestampMode mode) {
  if (line.too_long) return failure(DecodeError::kLineTooLong, kMaxLineLength);
  const std::string_view text = line.text;

  AdapterReply reply;
  if (line.terminator == kError) {
    // A BEL after stray characters still means "error", but the stray text is worth reporting:
    // it is reported here, and the caller still counts the BEL as a reply (slcan::Receiver).
    if (!text.empty()) return failure(DecodeError::kUnknownCommand, 0);
    reply.kind = AdapterReply::Kind::kError;
    return reply;
  }
  if (text.empty()) {
    reply.kind = AdapterReply::Kind::kOk;
    return reply;
  }
  switch (text[0]) {
    case 'z':
    case 'Z':
      if (text.size() != 1) return failure(DecodeError::kBadArgument, 1);
      reply.kind = AdapterReply::Kind::kTransmitAck;
      return reply;
    case 'V':
    case 'N':
      // Version and serial are 4 characters; the serial may be alphanumeric.
      if (text.size() != 5) {
        return failure(DecodeError::kLengthMismatch, std::min<std::size_t>(text.size(), 5));
      }
      reply.kind =
          text[0] == 'V' ? AdapterReply::Kind::kVersion : AdapterReply::Kind::kSerialNumber;
      reply.text = text.substr(1);
      return reply;
    case 'F': {
      if (text.size() != 3) {
        return failure(DecodeError::kLengthMismatch, std::min<std::size_t>(text.size(), 3));
      }
      std::uint32_t flags = 0;
      std::size_t bad = 0;
      if (!parse_hex(text, 1, 2, flags, bad)) return failure(DecodeError::kBadHex, bad);
      reply.kind = AdapterReply::Kind::kStatusFlags;
      reply.status_flags = static_cast<std::uint8_t>(flags);
      return reply;
    }
    case 't':
    case 'T':
    case 'r':
    case 'R': {
      const auto frame = decode_frame_body(text, mode);
      if (!frame) return Unexpected(frame.error());
      reply.kind = AdapterReply::Kind::kFrame;
      reply.frame = *frame;
      return reply;
    }
    default:
      return failure(DecodeError::kUnknownCommand, 0);
  }
}

Expected<AdapterCommand, SlcanError> parse_adapter_command(std::string_view line) {
  line = strip_cr(line);
  if (line.empty()) return failure(DecodeError::kEmptyLine, 0);

  AdapterCommand command;
  const auto single = [&](AdapterCommand::Kind kind) -> Expected<AdapterCommand, SlcanError> {
    if (line.size() != 1) return failure(DecodeError::kBadArgument, 1);
    command.kind = kind;
    return command;
  };
  switch (line[0]) {
    case 'O':
      return single(AdapterCommand::Kind::kOpen);
    case 'L':
      return single(AdapterCommand::Kind::kListenOnly);
    case 'C':
      return single(AdapterCommand::Kind::kClose);
    case 'V':
      return single(AdapterCommand::Kind::kVersion);
    case 'N':
      return single(AdapterCommand::Kind::kSerialNumber);
    case 'F':
      return single(AdapterCommand::Kind::kStatusFlags);
    case 'S':
      if (line.size() != 2 || line[1] < '0' || line[1] > '8') {
        return failure(DecodeError::kBadArgument, 1);
      }
      command.kind = AdapterCommand::Kind::kSetBitrate;
      command.bitrate_bps = kBitratesBps[static_cast<std::size_t>(line[1] - '0')];
      return command;
    case 'Z':
      if (line.size() != 2 || (line[1] != '0' && line[1] != '1')) {
        return failure(DecodeError::kBadArgument, 1);
      }
      command.kind = AdapterCommand::Kind::kTimestamps;
      command.timestamps_enabled = line[1] == '1';
      return command;
    case 't':
    case 'T':
    case 'r':
    case 'R': {
      const auto frame = decode_frame_body(line, TimestampMode::kAbsent);
      if (!frame) return Unexpected(frame.error());
      command.kind = AdapterCommand::Kind::kTransmit;
      command.frame = frame->frame;
      return command;
    }
    default:
      return failure(DecodeError::kUnknownCommand, 0);
  }
}

}  // namespace relay::can::slcan

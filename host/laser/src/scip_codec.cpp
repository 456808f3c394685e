#include "relay/laser/scip_codec.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>

namespace relay::laser {
namespace {

constexpr char kFirstCode = 0x30;
constexpr char kLastCode = 0x6F;  // 0x30 + 63

bool is_code_char(char c) {
  return c >= kFirstCode && c <= kLastCode;
}

Unexpected<ScipFailure> failure(ScipFailureKind kind, std::size_t line, std::string detail) {
  return Unexpected(ScipFailure{kind, line, std::move(detail)});
}

std::string fixed_digits(int value, int width) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%0*d", width, value);
  return buffer;
}

// Decimal digits only: from_chars alone would also take a leading '-', which no SCIP field has.
std::optional<int> parse_digits(std::string_view text) {
  if (text.empty() || text.size() > 9) return std::nullopt;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  int value = 0;
  const auto* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc{} || ptr != end) return std::nullopt;
  return value;
}

std::size_t chars_per_step(ScanEncoding encoding) {
  switch (encoding) {
    case ScanEncoding::kTwoChar:
      return 2;
    case ScanEncoding::kThreeChar:
      return 3;
    case ScanEncoding::kThreeCharIntensity:
      return 6;
  }
  return 3;
}

}  // namespace

std::string_view to_string(ScipFailureKind kind) {
  switch (kind) {
    case ScipFailureKind::kTruncated:
      return "truncated";
    case ScipFailureKind::kMissingStatus:
      return "missing_status";
    case ScipFailureKind::kMalformedLine:
      return "malformed_line";
    case ScipFailureKind::kChecksumMismatch:
      return "checksum_mismatch";
    case ScipFailureKind::kBadCharacter:
      return "bad_character";
    case ScipFailureKind::kBadTimestamp:
      return "bad_timestamp";
    case ScipFailureKind::kPayloadLength:
      return "payload_length";
    case ScipFailureKind::kBadKeyValue:
      return "bad_key_value";
    case ScipFailureKind::kEchoMismatch:
      return "echo_mismatch";
  }
  return "unknown";
}

std::string describe(const ScipFailure& f) {
  return std::string(to_string(f.kind)) + " at line " + std::to_string(f.line_index) + ": " +
         f.detail;
}

std::uint32_t ScipCodec::max_value(std::size_t chars) {
  if (chars == 0) return 0;
  if (chars >= 5) return 0x3FFFFFFFU;
  return (1U << (6 * chars)) - 1U;
}

std::optional<std::uint32_t> ScipCodec::decode_value(std::string_view chars) {
  if (chars.empty() || chars.size() > 4) return std::nullopt;
  std::uint32_t value = 0;
  for (char c : chars) {
    if (!is_code_char(c)) return std::nullopt;
    value = (value << 6) | static_cast<std::uint32_t>(c - kFirstCode);
  }
  return value;
}

void ScipCodec::append_encoded(std::string& out, std::uint32_t value, std::size_t chars) {
  value = std::min(value, max_value(chars));
  for (std::size_t i = chars; i-- > 0;) {
    out.push_back(static_cast<char>(((value >> (6 * i)) & 0x3FU) + kFirstCode));
  }
}

std::string ScipCodec::encode_value(std::uint32_t value, std::size_t chars) {
  std::string out;
  out.reserve(chars);
  append_encoded(out, value, chars);
  return out;
}

char ScipCodec::checksum(std::string_view bytes) {
  unsigned sum = 0;
  for (char c : bytes) sum += static_cast<unsigned char>(c);
  return static_cast<char>((sum & 0x3FU) + 0x30U);
}

bool ScipCodec::verify_line(std::string_view line, ScipLineFormat format) {
  if (line.size() < 2) return false;
  const char sum = line.back();
  std::string_view content = line.substr(0, line.size() - 1);
  if (format == ScipLineFormat::kKeyValue) {
    if (content.back() != ';') return false;
    content.remove_suffix(1);
  }
  return checksum(content) == sum;
}

std::string ScipCodec::build_command(std::string_view symbol, std::string_view parameters,
                                     std::string_view tag) {
  std::string out;
  out.reserve(symbol.size() + parameters.size() + tag.size() + 2);
  out.append(symbol).append(parameters);
  if (!tag.empty()) out.append(";").append(tag);
  out.push_back('\n');
  return out;
}

std::string ScipCodec::build_multi_scan_command(std::string_view symbol, int start_step,
                                                int end_step, int cluster_count, int scan_interval,
                                                int number_of_scans, std::string_view tag) {
  const std::string parameters = fixed_digits(start_step, 4) + fixed_digits(end_step, 4) +
                                 fixed_digits(cluster_count, 2) + fixed_digits(scan_interval, 1) +
                                 fixed_digits(number_of_scans, 2);
  return build_command(symbol, parameters, tag);
}

std::string ScipCodec::build_single_scan_command(std::string_view symbol, int start_step,
                                                 int end_step, int cluster_count,
                                                 std::string_view tag) {
  const std::string parameters =
      fixed_digits(start_step, 4) + fixed_digits(end_step, 4) + fixed_digits(cluster_count, 2);
  return build_command(symbol, parameters, tag);
}

Expected<ScanCommandFields, ScipFailure> ScipCodec::parse_scan_command(std::string_view line) {
  const auto malformed = [line](std::string why) {
    return failure(ScipFailureKind::kMalformedLine, 0,
                   "command '" + std::string(line) + "' " + std::move(why));
  };
  if (line.size() < 2) return malformed("is shorter than a symbol");
  // Only the six measurement commands have these fields (found by fuzz_scip_codec: any two
  // bytes, ';' included, passed for a symbol).
  if ((line[0] != 'M' && line[0] != 'G') || (line[1] != 'D' && line[1] != 'S' && line[1] != 'E')) {
    return malformed("is not a measurement command");
  }
  ScanCommandFields fields;
  fields.symbol = std::string(line.substr(0, 2));
  std::string_view rest = line.substr(2);
  if (const auto semicolon = rest.find(';'); semicolon != std::string_view::npos) {
    fields.tag = std::string(rest.substr(semicolon + 1));
    rest = rest.substr(0, semicolon);
  }
  const bool multi = fields.symbol[0] == 'M';
  const std::size_t expected = multi ? 13 : 10;
  if (rest.size() != expected) {
    return malformed("has " + std::to_string(rest.size()) + " parameter digits, not " +
                     std::to_string(expected));
  }
  const auto start = parse_digits(rest.substr(0, 4));
  const auto end = parse_digits(rest.substr(4, 4));
  const auto cluster = parse_digits(rest.substr(8, 2));
  if (!start || !end || !cluster) return malformed("has a step or cluster that is not decimal");
  fields.start_step = *start;
  fields.end_step = *end;
  fields.cluster_count = *cluster;
  if (multi) {
    const auto interval = parse_digits(rest.substr(10, 1));
    const auto scans = parse_digits(rest.substr(11, 2));
    if (!interval || !scans) return malformed("has an interval or scan count that is not decimal");
    fields.scan_interval = *interval;
    fields.number_of_scans = *scans;
  }
  return fields;
}

Expected<ScipReply, ScipFailure> ScipCodec::parse_reply(std::string_view block,
                                                        ScipLineFormat format) {
  if (block.size() < 2 || block.substr(block.size() - 2) != "\n\n") {
    return failure(ScipFailureKind::kTruncated, 0,
                   "reply of " + std::to_string(block.size()) + " bytes does not end with LF LF");
  }
  block.remove_suffix(1);  // keep the LF that ends the last line

  ScipReply reply;
  std::size_t line_index = 0;
  std::size_t position = 0;
  while (position < block.size()) {
    const std::size_t lf = block.find('\n', position);
    // lf cannot be npos: the block ends with LF by construction above.
    std::string_view line = block.substr(position, lf - position);
    position = lf + 1;
    if (line.empty()) {
      return failure(ScipFailureKind::kMalformedLine, line_index, "empty line inside the reply");
    }
    if (line_index == 0) {
      reply.echo = std::string(line);
    } else if (line_index == 1) {
      if (line.size() == 1) {
        // The SCIP1.1 -> 2.0 switch answers a bare "0" without a sum, and nothing after it.
        // Anything else unsummed is damage, not a status (found by fuzz_scip_codec).
        if (line != "0" || position != block.size()) {
          return failure(ScipFailureKind::kMalformedLine, line_index,
                         "unsummed status '" + std::string(line) + "'");
        }
        reply.status = std::string(line);
      } else if (line.size() == 3) {
        if (!verify_line(line, ScipLineFormat::kEncoded)) {
          return failure(ScipFailureKind::kChecksumMismatch, line_index,
                         "status line '" + std::string(line) + "'");
        }
        reply.status = std::string(line.substr(0, 2));
      } else {
        return failure(ScipFailureKind::kMalformedLine, line_index,
                       "status line must be 3 characters, got " + std::to_string(line.size()));
      }
    } else {
      const bool too_long =
          format == ScipLineFormat::kEncoded && line.size() > kScipDataLineChars + 1;
      if (line.size() < 2 || too_long) {
        return failure(ScipFailureKind::kMalformedLine, line_index,
                       "data line of " + std::to_string(line.size()) + " characters");
      }
      if (!verify_line(line, format)) {
        return failure(format == ScipLineFormat::kKeyValue && line[line.size() - 2] != ';'
                           ? ScipFailureKind::kBadKeyValue
                           : ScipFailureKind::kChecksumMismatch,
                       line_index, "data line '" + std::string(line) + "'");
      }
      line.remove_suffix(format == ScipLineFormat::kKeyValue ? 2 : 1);
      reply.lines.emplace_back(line);
    }
    ++line_index;
  }
  if (line_index < 2) {
    return failure(ScipFailureKind::kMissingStatus, line_index, "reply has no status line");
  }
  return reply;
}

Expected<ScanPayload, ScipFailure> ScipCodec::decode_scan(const ScipReply& reply,
                                                          ScanEncoding encoding) {
  if (reply.lines.empty()) {
    return failure(ScipFailureKind::kBadTimestamp, 2, "no timestamp line");
  }
  const std::string& stamp = reply.lines.front();
  const auto timestamp = stamp.size() == 4 ? decode_value(stamp) : std::nullopt;
  if (!timestamp) {
    return failure(ScipFailureKind::kBadTimestamp, 2,
                   "timestamp '" + stamp + "' is not 4 encoded characters");
  }
  ScanPayload payload;
  payload.timestamp_ms = *timestamp;

  std::string joined;
  std::size_t total = 0;
  for (std::size_t i = 1; i < reply.lines.size(); ++i) total += reply.lines[i].size();
  joined.reserve(total);
  for (std::size_t i = 1; i < reply.lines.size(); ++i) {
    // Only the last line may be shorter than 64: a short line in the middle means lost bytes.
    if (i + 1 < reply.lines.size() && reply.lines[i].size() != kScipDataLineChars) {
      return failure(ScipFailureKind::kMalformedLine, i + 2,
                     "data line of " + std::to_string(reply.lines[i].size()) +
                         " characters before the last line");
    }
    joined += reply.lines[i];
  }
  const std::size_t step_chars = chars_per_step(encoding);
  if (joined.size() % step_chars != 0) {
    return failure(ScipFailureKind::kPayloadLength, reply.lines.size() + 1,
                   std::to_string(joined.size()) + " data characters is not a multiple of " +
                       std::to_string(step_chars));
  }
  const std::size_t steps = joined.size() / step_chars;
  const std::size_t range_chars = encoding == ScanEncoding::kTwoChar ? 2 : 3;
  payload.ranges_mm.reserve(steps);
  if (encoding == ScanEncoding::kThreeCharIntensity) payload.intensities.reserve(steps);
  std::string_view data = joined;
  for (std::size_t s = 0; s < steps; ++s) {
    const std::string_view step = data.substr(s * step_chars, step_chars);
    const auto range = decode_value(step.substr(0, range_chars));
    if (!range) {
      return failure(ScipFailureKind::kBadCharacter, 0,
                     "step " + std::to_string(s) + " range '" + std::string(step) + "'");
    }
    payload.ranges_mm.push_back(*range);
    if (encoding == ScanEncoding::kThreeCharIntensity) {
      const auto intensity = decode_value(step.substr(3, 3));
      if (!intensity) {
        return failure(ScipFailureKind::kBadCharacter, 0,
                       "step " + std::to_string(s) + " intensity '" + std::string(step) + "'");
      }
      payload.intensities.push_back(*intensity);
    }
  }
  return payload;
}

Expected<KeyValues, ScipFailure> ScipCodec::parse_key_values(const ScipReply& reply) {
  KeyValues values;
  for (std::size_t i = 0; i < reply.lines.size(); ++i) {
    const std::string& line = reply.lines[i];
    const auto colon = line.find(':');
    if (colon == std::string::npos || colon == 0) {
      return failure(ScipFailureKind::kBadKeyValue, i + 2, "no KEY: in '" + line + "'");
    }
    values.emplace(line.substr(0, colon), line.substr(colon + 1));
  }
  return values;
}

Expected<std::uint32_t, ScipFailure> ScipCodec::decode_time_reply(const ScipReply& reply) {
  if (reply.status != "00") {
    return failure(ScipFailureKind::kMissingStatus, 1,
                   "time reply has status '" + reply.status + "', not 00");
  }
  if (reply.lines.size() != 1) {
    return failure(ScipFailureKind::kBadTimestamp, 2,
                   "time reply has " + std::to_string(reply.lines.size()) + " data lines, not 1");
  }
  const std::string& stamp = reply.lines.front();
  const auto value = stamp.size() == 4 ? decode_value(stamp) : std::nullopt;
  if (!value) {
    return failure(ScipFailureKind::kBadTimestamp, 2,
                   "time '" + stamp + "' is not 4 encoded characters");
  }
  return *value;
}

std::string ScipCodec::encode_time_reply(std::string_view echo, std::uint32_t timestamp_ms) {
  return encode_scan_reply(echo, "00", timestamp_ms, {});
}

std::string ScipCodec::encode_status_reply(std::string_view echo, std::string_view status) {
  std::string out;
  out.reserve(echo.size() + 7);
  out.append(echo).push_back('\n');
  out.append(status).push_back(checksum(status));
  out.append("\n\n");
  return out;
}

std::string ScipCodec::encode_key_value_reply(
    std::string_view echo, std::string_view status,
    std::span<const std::pair<std::string, std::string>> fields) {
  std::string out(echo);
  out.push_back('\n');
  out.append(status).push_back(checksum(status));
  out.push_back('\n');
  for (const auto& [key, value] : fields) {
    const std::string content = key + ":" + value;
    out.append(content).push_back(';');
    out.push_back(checksum(content));
    out.push_back('\n');
  }
  out.push_back('\n');
  return out;
}

std::string ScipCodec::encode_scan_payload(std::span<const std::uint32_t> ranges_mm,
                                           std::span<const std::uint32_t> intensities,
                                           ScanEncoding encoding) {
  std::string out;
  out.reserve(ranges_mm.size() * chars_per_step(encoding));
  const std::size_t range_chars = encoding == ScanEncoding::kTwoChar ? 2 : 3;
  for (std::size_t i = 0; i < ranges_mm.size(); ++i) {
    append_encoded(out, ranges_mm[i], range_chars);
    if (encoding == ScanEncoding::kThreeCharIntensity) {
      append_encoded(out, i < intensities.size() ? intensities[i] : 0U, 3);
    }
  }
  return out;
}

std::string ScipCodec::encode_scan_reply(std::string_view echo, std::string_view status,
                                         std::uint32_t timestamp_ms, std::string_view payload) {
  std::string out;
  out.reserve(echo.size() + payload.size() + payload.size() / kScipDataLineChars * 2 + 16);
  out.append(echo).push_back('\n');
  out.append(status).push_back(checksum(status));
  out.push_back('\n');
  const std::string stamp = encode_value(timestamp_ms % kScipTimestampModulus, 4);
  out.append(stamp).push_back(checksum(stamp));
  out.push_back('\n');
  for (std::size_t offset = 0; offset < payload.size(); offset += kScipDataLineChars) {
    const std::string_view line = payload.substr(offset, kScipDataLineChars);
    out.append(line).push_back(checksum(line));
    out.push_back('\n');
  }
  out.push_back('\n');
  return out;
}

std::string ScipCodec::describe_status(std::string_view symbol, std::string_view status) {
  if (status == "00") return "command received without error";
  if (status == "99") return "measurement data follows";
  if (status.size() == 2 && status[0] == '0' && status[1] >= 'A' && status[1] <= 'I') {
    switch (status[1]) {
      case 'A':
        return "unable to create transmission data or reply command internally";
      case 'B':
        return "buffer shortage or command repeated that is already processed";
      case 'C':
        return "command with insufficient parameters 1";
      case 'D':
        return "undefined command 1";
      case 'E':
        return "undefined command 2";
      case 'F':
        return "command with insufficient parameters 2";
      case 'G':
        return "string characters in command exceed 16 letters";
      case 'H':
        return "string characters have invalid letters";
      case 'I':
        return "sensor is in firmware update mode";
    }
  }
  const auto code = parse_digits(status);
  const bool measurement = symbol.size() == 2 && (symbol[0] == 'M' || symbol[0] == 'G') &&
                           (symbol[1] == 'D' || symbol[1] == 'S' || symbol[1] == 'E');
  if (code && measurement) {
    switch (*code) {
      case 1:
        return "starting step has non-numeric value";
      case 2:
        return "end step has non-numeric value";
      case 3:
        return "cluster count has non-numeric value";
      case 4:
        return "end step is out of range";
      case 5:
        return "end step is smaller than starting step";
      case 6:
        return "scan interval has non-numeric value";
      case 7:
        return "number of scans has non-numeric value";
      case 10:
        return "laser is off";
      case 98:
        return "resumption of process after confirming normal laser operation";
      default:
        break;
    }
    if (*code >= 21 && *code <= 49) return "processing stopped to verify the error";
    if (*code >= 50 && *code <= 97) return "hardware trouble (laser, motor malfunction)";
  }
  if (code && symbol == "TM") {
    // C-42-03320B section 8.6.
    switch (*code) {
      case 1:
        return "invalid control code";
      case 2:
        return "adjust mode is already on";
      case 3:
        return "adjust mode is already off";
      case 4:
        return "adjust mode is off when requested for time";
      case 10:
        return "refused while measuring";
      default:
        break;
    }
  }
  if (code && symbol == "RB" && *code == 1) {
    return "reboot armed: a second RB within 1 s reboots the sensor";
  }
  if (code && symbol == "BM") {
    if (*code == 1) return "unable to control due to laser malfunction";
    if (*code == 2) return "laser is already on";
  }
  return "unknown status '" + std::string(status) + "' for command " + std::string(symbol);
}

}  // namespace relay::laser

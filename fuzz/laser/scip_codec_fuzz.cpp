// The SCIP 2.0 codec on arbitrary bytes: value encodings, sums, replies, scan payloads,
// key-value lines, measurement commands. What decodes must encode back to the same thing.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "relay/fuzz/byte_reader.hpp"
#include "relay/fuzz/check.hpp"
#include "relay/laser/scip_codec.hpp"

using relay::laser::ScanEncoding;
using relay::laser::ScipCodec;
using relay::laser::ScipLineFormat;
using relay::laser::ScipReply;

namespace {

void check_values(std::string_view bytes) {
  for (std::size_t chars = 1; chars <= 4 && chars <= bytes.size(); ++chars) {
    const std::string_view text = bytes.substr(0, chars);
    if (const auto value = ScipCodec::decode_value(text)) {
      RELAY_FUZZ_CHECK(*value <= ScipCodec::max_value(chars));
      // Each character carries 6 bits exactly: decoding is a bijection on the alphabet.
      RELAY_FUZZ_CHECK(ScipCodec::encode_value(*value, chars) == text);
    }
  }
  RELAY_FUZZ_CHECK(!ScipCodec::decode_value(std::string_view{}).has_value());
}

void check_round_trip_of(std::uint32_t value) {
  for (std::size_t chars = 1; chars <= 4; ++chars) {
    const std::string text = ScipCodec::encode_value(value, chars);
    RELAY_FUZZ_CHECK(text.size() == chars);
    const auto back = ScipCodec::decode_value(text);
    RELAY_FUZZ_CHECK(back.has_value());
    const std::uint32_t expected =
        value < ScipCodec::max_value(chars) ? value : ScipCodec::max_value(chars);
    RELAY_FUZZ_CHECK(*back == expected);  // saturated, never wrapped
  }
}

void check_sums(std::string_view bytes) {
  const std::string content(bytes.substr(0, 80));
  const std::string encoded = content + ScipCodec::checksum(content);
  // A line is content and its sum; a lone sum character is no line.
  RELAY_FUZZ_CHECK(ScipCodec::verify_line(encoded, ScipLineFormat::kEncoded) == !content.empty());
  const std::string key_value = content + ";" + ScipCodec::checksum(content);
  RELAY_FUZZ_CHECK(ScipCodec::verify_line(key_value, ScipLineFormat::kKeyValue));
  // No crash, whatever the line.
  (void)ScipCodec::verify_line(bytes, ScipLineFormat::kEncoded);
  (void)ScipCodec::verify_line(bytes, ScipLineFormat::kKeyValue);
}

std::string reencode(const ScipReply& reply, ScipLineFormat format) {
  std::string out = reply.echo + "\n" + reply.status + ScipCodec::checksum(reply.status) + "\n";
  for (const auto& line : reply.lines) {
    out += line;
    if (format == ScipLineFormat::kKeyValue) out += ";";
    out += ScipCodec::checksum(line);
    out += "\n";
  }
  return out + "\n";
}

void check_scan(const ScipReply& reply, ScanEncoding encoding) {
  const auto scan = ScipCodec::decode_scan(reply, encoding);
  if (!scan) return;
  const auto& value = scan.value();
  RELAY_FUZZ_CHECK(value.timestamp_ms < relay::laser::kScipTimestampModulus);
  if (encoding == ScanEncoding::kThreeCharIntensity) {
    RELAY_FUZZ_CHECK(value.intensities.size() == value.ranges_mm.size());
  } else {
    RELAY_FUZZ_CHECK(value.intensities.empty());
  }
  // Encode what was decoded and decode again: the same scan.
  const std::string payload =
      ScipCodec::encode_scan_payload(value.ranges_mm, value.intensities, encoding);
  const std::string block =
      ScipCodec::encode_scan_reply(reply.echo, reply.status, value.timestamp_ms, payload);
  const auto again = ScipCodec::parse_reply(block);
  RELAY_FUZZ_CHECK(again.has_value());
  const auto rescan = ScipCodec::decode_scan(again.value(), encoding);
  RELAY_FUZZ_CHECK(rescan.has_value());
  RELAY_FUZZ_CHECK(rescan.value().timestamp_ms == value.timestamp_ms);
  RELAY_FUZZ_CHECK(rescan.value().ranges_mm == value.ranges_mm);
  RELAY_FUZZ_CHECK(rescan.value().intensities == value.intensities);
}

void check_reply(std::string_view bytes, ScipLineFormat format) {
  const auto parsed = ScipCodec::parse_reply(bytes, format);
  if (!parsed) return;
  const ScipReply& reply = parsed.value();
  RELAY_FUZZ_CHECK(!reply.echo.empty());
  RELAY_FUZZ_CHECK(reply.echo.find('\n') == std::string::npos);
  RELAY_FUZZ_CHECK(reply.status.size() == 1 || reply.status.size() == 2);
  for (const auto& line : reply.lines) {
    RELAY_FUZZ_CHECK(line.find('\n') == std::string::npos);
    if (format == ScipLineFormat::kEncoded) {
      RELAY_FUZZ_CHECK(line.size() <= relay::laser::kScipDataLineChars);
    }
  }
  // With a summed status the block is determined by what was parsed: byte-exact round trip.
  if (reply.status.size() == 2) RELAY_FUZZ_CHECK(reencode(reply, format) == bytes);
  if (format == ScipLineFormat::kEncoded) {
    check_scan(reply, ScanEncoding::kTwoChar);
    check_scan(reply, ScanEncoding::kThreeChar);
    check_scan(reply, ScanEncoding::kThreeCharIntensity);
    if (const auto time = ScipCodec::decode_time_reply(reply)) {
      RELAY_FUZZ_CHECK(ScipCodec::encode_time_reply(reply.echo, time.value()) == bytes);
    }
  } else if (const auto values = ScipCodec::parse_key_values(reply)) {
    for (const auto& [key, value] : values.value()) {
      RELAY_FUZZ_CHECK(!key.empty());
      RELAY_FUZZ_CHECK(key.find(':') == std::string::npos);
    }
  }
  (void)ScipCodec::describe_status(reply.echo.substr(0, 2), reply.status);
}

void check_command(std::string_view bytes) {
  const std::string_view line = bytes.substr(0, bytes.find('\n'));
  const auto fields = ScipCodec::parse_scan_command(line);
  if (!fields) return;
  RELAY_FUZZ_CHECK(fields->start_step >= 0 && fields->start_step <= 9999);
  RELAY_FUZZ_CHECK(fields->end_step >= 0 && fields->end_step <= 9999);
  RELAY_FUZZ_CHECK(fields->cluster_count >= 0 && fields->cluster_count <= 99);
  const bool multi = fields->symbol[0] == 'M';
  std::string rebuilt =
      multi ? ScipCodec::build_multi_scan_command(fields->symbol, fields->start_step,
                                                  fields->end_step, fields->cluster_count,
                                                  fields->scan_interval, fields->number_of_scans)
            : ScipCodec::build_single_scan_command(fields->symbol, fields->start_step,
                                                   fields->end_step, fields->cluster_count);
  rebuilt.pop_back();  // LF
  RELAY_FUZZ_CHECK(fields->symbol == line.substr(0, 2));
  if (line.find(';', 2) != std::string_view::npos) rebuilt += ";" + fields->tag;
  RELAY_FUZZ_CHECK(rebuilt == line);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  check_values(bytes);
  relay::fuzz::ByteReader reader(data, size);
  check_round_trip_of(reader.take<std::uint32_t>());
  check_sums(bytes);
  check_reply(bytes, ScipLineFormat::kEncoded);
  check_reply(bytes, ScipLineFormat::kKeyValue);
  check_command(bytes);
  return 0;
}

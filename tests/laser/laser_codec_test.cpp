#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "relay/laser/scip_codec.hpp"

namespace relay::laser {
namespace {

// Examples from the SCIP 2.0 specification's encoding section.
TEST(ScipCodecEncoding, DecodesSpecificationExamples) {
  EXPECT_EQ(ScipCodec::decode_value("CB"), 1234U);
  EXPECT_EQ(ScipCodec::decode_value("1Dh"), 5432U);
  EXPECT_EQ(ScipCodec::decode_value("m2@0"), 16000000U);
}

TEST(ScipCodecEncoding, EncodesSpecificationExamples) {
  EXPECT_EQ(ScipCodec::encode_value(1234, 2), "CB");
  EXPECT_EQ(ScipCodec::encode_value(5432, 3), "1Dh");
  EXPECT_EQ(ScipCodec::encode_value(16000000, 4), "m2@0");
}

TEST(ScipCodecEncoding, RoundTripsBoundaryValues) {
  for (std::size_t chars = 1; chars <= 4; ++chars) {
    const std::uint32_t max = ScipCodec::max_value(chars);
    for (std::uint32_t v : {0U, 1U, max / 2, max}) {
      EXPECT_EQ(ScipCodec::decode_value(ScipCodec::encode_value(v, chars)), v) << chars;
    }
  }
  EXPECT_EQ(ScipCodec::max_value(3), 262143U);
}

TEST(ScipCodecEncoding, SaturatesValuesThatDoNotFit) {
  EXPECT_EQ(ScipCodec::encode_value(5000, 2), ScipCodec::encode_value(4095, 2));
}

TEST(ScipCodecEncoding, RejectsCharactersOutsideTheAlphabet) {
  EXPECT_FALSE(ScipCodec::decode_value("").has_value());
  EXPECT_FALSE(ScipCodec::decode_value("0/0").has_value());  // 0x2F below 0x30
  EXPECT_FALSE(ScipCodec::decode_value("0p").has_value());   // 0x70 above 0x6F
  EXPECT_FALSE(ScipCodec::decode_value("00000").has_value());
}

// Sums as real sensors send them (status lines, and PP/VV lines where ';' is not summed).
TEST(ScipCodecChecksum, MatchesSensorOutput) {
  EXPECT_EQ(ScipCodec::checksum("00"), 'P');
  EXPECT_EQ(ScipCodec::checksum("99"), 'b');
  EXPECT_EQ(ScipCodec::checksum("02"), 'R');
  EXPECT_EQ(ScipCodec::checksum("0E"), 'e');
  EXPECT_TRUE(ScipCodec::verify_line("DMIN:23;7", ScipLineFormat::kKeyValue));
  EXPECT_TRUE(ScipCodec::verify_line("AFRT:540;0", ScipLineFormat::kKeyValue));
  EXPECT_TRUE(ScipCodec::verify_line("SCAN:2400;U", ScipLineFormat::kKeyValue));
  EXPECT_TRUE(ScipCodec::verify_line("PROT:SCIP 2.0;N", ScipLineFormat::kKeyValue));
  EXPECT_FALSE(ScipCodec::verify_line("DMIN:23;8", ScipLineFormat::kKeyValue));
  EXPECT_FALSE(ScipCodec::verify_line("DMIN:237", ScipLineFormat::kKeyValue));
}

TEST(ScipCodecCommand, BuildsMeasurementCommandsByteExact) {
  EXPECT_EQ(ScipCodec::build_multi_scan_command("MD", 0, 1080, 1, 0, 0), "MD0000108001000\n");
  EXPECT_EQ(ScipCodec::build_multi_scan_command("ME", 44, 725, 3, 1, 5, "ab"),
            "ME0044072503105;ab\n");
  EXPECT_EQ(ScipCodec::build_single_scan_command("GD", 0, 1080, 1), "GD0000108001\n");
  EXPECT_EQ(ScipCodec::build_command("BM"), "BM\n");
  EXPECT_EQ(ScipCodec::build_command("QT", {}, "x1"), "QT;x1\n");
}

TEST(ScipCodecCommand, ParsesEchoedMeasurementCommands) {
  const auto md = ScipCodec::parse_scan_command("MD0010075002105;tag");
  ASSERT_TRUE(md.has_value());
  EXPECT_EQ(md->symbol, "MD");
  EXPECT_EQ(md->start_step, 10);
  EXPECT_EQ(md->end_step, 750);
  EXPECT_EQ(md->cluster_count, 2);
  EXPECT_EQ(md->scan_interval, 1);
  EXPECT_EQ(md->number_of_scans, 5);
  EXPECT_EQ(md->tag, "tag");
  EXPECT_FALSE(ScipCodec::parse_scan_command("MD00100750").has_value());
  EXPECT_FALSE(ScipCodec::parse_scan_command("GD00x0075001").has_value());
}

// GD of two steps (1000 mm, 2000 mm) at timestamp 0, worked out by hand from the specification.
constexpr const char* kTwoStepGd = "GD0000000100\n00P\n00000\n0?X0O@6\n\n";

TEST(ScipCodecReply, EncodesAScanReplyByteExact) {
  const std::vector<std::uint32_t> ranges{1000, 2000};
  const std::string payload = ScipCodec::encode_scan_payload(ranges, {}, ScanEncoding::kThreeChar);
  EXPECT_EQ(payload, "0?X0O@");
  EXPECT_EQ(ScipCodec::encode_scan_reply("GD0000000100", "00", 0, payload), kTwoStepGd);
}

TEST(ScipCodecReply, DecodesAScanReplyByteExact) {
  const auto reply = ScipCodec::parse_reply(kTwoStepGd);
  ASSERT_TRUE(reply.ok()) << describe(reply.failure());
  EXPECT_EQ(reply.value().echo, "GD0000000100");
  EXPECT_EQ(reply.value().status, "00");
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.ok()) << describe(scan.failure());
  EXPECT_EQ(scan.value().timestamp_ms, 0U);
  EXPECT_EQ(scan.value().ranges_mm, (std::vector<std::uint32_t>{1000, 2000}));
}

std::vector<std::uint32_t> ramp(std::size_t n) {
  std::vector<std::uint32_t> values(n);
  for (std::size_t i = 0; i < n; ++i) values[i] = static_cast<std::uint32_t>(20 + 17 * i);
  return values;
}

TEST(ScipCodecReply, SplitsDataIntoSixtyFourCharacterLines) {
  const auto ranges = ramp(1081);
  const std::string payload = ScipCodec::encode_scan_payload(ranges, {}, ScanEncoding::kThreeChar);
  ASSERT_EQ(payload.size(), 3243U);
  const std::string block = ScipCodec::encode_scan_reply("MD0000108001000", "99", 123456, payload);
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t lf; (lf = block.find('\n', start)) != std::string::npos; start = lf + 1) {
    lines.push_back(block.substr(start, lf - start));
  }
  // echo, status, timestamp, 50 full lines, one of 43, blank
  ASSERT_EQ(lines.size(), 3U + 51U + 1U);
  EXPECT_EQ(lines[1], "99b");
  for (std::size_t i = 3; i < 53; ++i) EXPECT_EQ(lines[i].size(), 65U) << i;
  EXPECT_EQ(lines[53].size(), 44U);
  EXPECT_TRUE(lines[54].empty());

  const auto reply = ScipCodec::parse_reply(block);
  ASSERT_TRUE(reply.ok()) << describe(reply.failure());
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.ok()) << describe(scan.failure());
  EXPECT_EQ(scan.value().timestamp_ms, 123456U);
  EXPECT_EQ(scan.value().ranges_mm, ranges);
}

TEST(ScipCodecReply, RoundTripsIntensitiesAndTwoCharacterData) {
  const auto ranges = ramp(100);
  const auto intensities = ramp(100);
  const std::string me = ScipCodec::encode_scan_reply(
      "ME0000009901000", "99", 42,
      ScipCodec::encode_scan_payload(ranges, intensities, ScanEncoding::kThreeCharIntensity));
  const auto me_scan =
      ScipCodec::decode_scan(ScipCodec::parse_reply(me).value(), ScanEncoding::kThreeCharIntensity);
  ASSERT_TRUE(me_scan.ok()) << describe(me_scan.failure());
  EXPECT_EQ(me_scan.value().ranges_mm, ranges);
  EXPECT_EQ(me_scan.value().intensities, intensities);

  const std::string ms = ScipCodec::encode_scan_reply(
      "MS0000009901000", "99", 42,
      ScipCodec::encode_scan_payload(ranges, {}, ScanEncoding::kTwoChar));
  const auto ms_scan =
      ScipCodec::decode_scan(ScipCodec::parse_reply(ms).value(), ScanEncoding::kTwoChar);
  ASSERT_TRUE(ms_scan.ok()) << describe(ms_scan.failure());
  EXPECT_EQ(ms_scan.value().ranges_mm, ranges);
}

TEST(ScipCodecReply, TimestampWrapsAtTwentyFourBits) {
  const std::string block =
      ScipCodec::encode_scan_reply("GD0000000100", "00", kScipTimestampModulus + 5, "0?X0O@");
  const auto scan =
      ScipCodec::decode_scan(ScipCodec::parse_reply(block).value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.ok());
  EXPECT_EQ(scan.value().timestamp_ms, 5U);
}

TEST(ScipCodecReply, RejectsACorruptedDataChecksum) {
  std::string block = kTwoStepGd;
  block[block.find("0?X")] = '1';  // content changes, sum does not
  const auto reply = ScipCodec::parse_reply(block);
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.failure().kind, ScipFailureKind::kChecksumMismatch);
  EXPECT_EQ(reply.failure().line_index, 3U);
}

TEST(ScipCodecReply, RejectsACorruptedStatusChecksum) {
  const auto reply = ScipCodec::parse_reply("BM\n00Q\n\n");
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.failure().kind, ScipFailureKind::kChecksumMismatch);
  EXPECT_EQ(reply.failure().line_index, 1U);
}

TEST(ScipCodecReply, RejectsTruncatedReplies) {
  const std::string block = kTwoStepGd;
  for (std::size_t cut : {block.size() - 1, block.size() - 5, std::size_t{3}}) {
    const auto reply = ScipCodec::parse_reply(std::string_view(block).substr(0, cut));
    ASSERT_FALSE(reply.ok()) << cut;
    EXPECT_EQ(reply.failure().kind, ScipFailureKind::kTruncated) << cut;
  }
  const auto no_status = ScipCodec::parse_reply("BM\n\n");
  ASSERT_FALSE(no_status.ok());
  EXPECT_EQ(no_status.failure().kind, ScipFailureKind::kMissingStatus);
}

TEST(ScipCodecReply, RejectsAScanWithAMissingMiddleLine) {
  const auto ranges = ramp(100);  // 300 chars: 4 full lines + 44
  const std::string block = ScipCodec::encode_scan_reply(
      "MD0000009901000", "99", 1,
      ScipCodec::encode_scan_payload(ranges, {}, ScanEncoding::kThreeChar));
  // Drop the second data line: every remaining sum is fine, but the payload is short.
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t lf; (lf = block.find('\n', start)) != std::string::npos; start = lf + 1) {
    lines.push_back(block.substr(start, lf - start));
  }
  lines.erase(lines.begin() + 4);
  std::string damaged;
  for (const auto& line : lines) damaged += line + "\n";
  const auto reply = ScipCodec::parse_reply(damaged);
  ASSERT_TRUE(reply.ok()) << describe(reply.failure());
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_FALSE(scan.ok());
  EXPECT_EQ(scan.failure().kind, ScipFailureKind::kPayloadLength);
}

TEST(ScipCodecReply, RejectsABadTimestamp) {
  const auto reply = ScipCodec::parse_reply("GD0000000100\n00P\n000@\n\n");  // 3-char stamp
  ASSERT_TRUE(reply.ok());
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_FALSE(scan.ok());
  EXPECT_EQ(scan.failure().kind, ScipFailureKind::kBadTimestamp);
}

TEST(ScipCodecReply, RejectsAnOverlongDataLine) {
  std::string line(65, '0');
  line.push_back(ScipCodec::checksum(line));
  const auto reply = ScipCodec::parse_reply("GD0000000100\n00P\n00000\n" + line + "\n\n");
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.failure().kind, ScipFailureKind::kMalformedLine);
}

TEST(ScipCodecKeyValue, RoundTripsAndParsesPpLines) {
  const std::vector<std::pair<std::string, std::string>> fields{
      {"MODL", "UST-10LX"}, {"DMIN", "20"}, {"AFRT", "540"}};
  const std::string block = ScipCodec::encode_key_value_reply("PP", "00", fields);
  EXPECT_EQ(block.substr(0, 7), "PP\n00P\n");
  EXPECT_NE(block.find("AFRT:540;0\n"), std::string::npos);
  const auto reply = ScipCodec::parse_reply(block, ScipLineFormat::kKeyValue);
  ASSERT_TRUE(reply.ok()) << describe(reply.failure());
  const auto values = ScipCodec::parse_key_values(reply.value());
  ASSERT_TRUE(values.ok());
  EXPECT_EQ(values.value().at("MODL"), "UST-10LX");
  EXPECT_EQ(values.value().at("DMIN"), "20");
}

TEST(ScipCodecKeyValue, RejectsALineWithoutSemicolonOrKey) {
  const auto no_semicolon =
      ScipCodec::parse_reply("PP\n00P\nDMIN:237\n\n", ScipLineFormat::kKeyValue);
  ASSERT_FALSE(no_semicolon.ok());
  EXPECT_EQ(no_semicolon.failure().kind, ScipFailureKind::kBadKeyValue);

  const std::string content = "NOKEY";
  const std::string line = content + ";" + ScipCodec::checksum(content);
  const auto reply = ScipCodec::parse_reply("PP\n00P\n" + line + "\n\n", ScipLineFormat::kKeyValue);
  ASSERT_TRUE(reply.ok());
  const auto values = ScipCodec::parse_key_values(reply.value());
  ASSERT_FALSE(values.ok());
  EXPECT_EQ(values.failure().kind, ScipFailureKind::kBadKeyValue);
}

TEST(ScipCodecStatus, DescribesStatusCodes) {
  EXPECT_EQ(ScipCodec::describe_status("MD", "04"), "end step is out of range");
  EXPECT_EQ(ScipCodec::describe_status("GD", "10"), "laser is off");
  EXPECT_EQ(ScipCodec::describe_status("BM", "02"), "laser is already on");
  EXPECT_EQ(ScipCodec::describe_status("XX", "0E"), "undefined command 2");
  EXPECT_NE(ScipCodec::describe_status("MD", "60").find("hardware"), std::string::npos);
}

}  // namespace
}  // namespace relay::laser

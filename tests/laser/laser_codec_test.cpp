#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "relay/laser/scip_codec.hpp"
#include "relay/laser/scip_reply_framer.hpp"
#include "relay/laser/sensor_clock_estimator.hpp"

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
  ASSERT_TRUE(reply.has_value()) << describe(reply.error());
  EXPECT_EQ(reply.value().echo, "GD0000000100");
  EXPECT_EQ(reply.value().status, "00");
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.has_value()) << describe(scan.error());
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
  ASSERT_TRUE(reply.has_value()) << describe(reply.error());
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.has_value()) << describe(scan.error());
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
  ASSERT_TRUE(me_scan.has_value()) << describe(me_scan.error());
  EXPECT_EQ(me_scan.value().ranges_mm, ranges);
  EXPECT_EQ(me_scan.value().intensities, intensities);

  const std::string ms = ScipCodec::encode_scan_reply(
      "MS0000009901000", "99", 42,
      ScipCodec::encode_scan_payload(ranges, {}, ScanEncoding::kTwoChar));
  const auto ms_scan =
      ScipCodec::decode_scan(ScipCodec::parse_reply(ms).value(), ScanEncoding::kTwoChar);
  ASSERT_TRUE(ms_scan.has_value()) << describe(ms_scan.error());
  EXPECT_EQ(ms_scan.value().ranges_mm, ranges);
}

TEST(ScipCodecReply, TimestampWrapsAtTwentyFourBits) {
  const std::string block =
      ScipCodec::encode_scan_reply("GD0000000100", "00", kScipTimestampModulus + 5, "0?X0O@");
  const auto scan =
      ScipCodec::decode_scan(ScipCodec::parse_reply(block).value(), ScanEncoding::kThreeChar);
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan.value().timestamp_ms, 5U);
}

TEST(ScipCodecReply, RejectsACorruptedDataChecksum) {
  std::string block = kTwoStepGd;
  block[block.find("0?X")] = '1';  // content changes, sum does not
  const auto reply = ScipCodec::parse_reply(block);
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().kind, ScipFailureKind::kChecksumMismatch);
  EXPECT_EQ(reply.error().line_index, 3U);
}

TEST(ScipCodecReply, RejectsACorruptedStatusChecksum) {
  const auto reply = ScipCodec::parse_reply("BM\n00Q\n\n");
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().kind, ScipFailureKind::kChecksumMismatch);
  EXPECT_EQ(reply.error().line_index, 1U);
}

TEST(ScipCodecReply, RejectsTruncatedReplies) {
  const std::string block = kTwoStepGd;
  for (std::size_t cut : {block.size() - 1, block.size() - 5, std::size_t{3}}) {
    const auto reply = ScipCodec::parse_reply(std::string_view(block).substr(0, cut));
    ASSERT_FALSE(reply.has_value()) << cut;
    EXPECT_EQ(reply.error().kind, ScipFailureKind::kTruncated) << cut;
  }
  const auto no_status = ScipCodec::parse_reply("BM\n\n");
  ASSERT_FALSE(no_status.has_value());
  EXPECT_EQ(no_status.error().kind, ScipFailureKind::kMissingStatus);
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
  ASSERT_TRUE(reply.has_value()) << describe(reply.error());
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_FALSE(scan.has_value());
  EXPECT_EQ(scan.error().kind, ScipFailureKind::kPayloadLength);
}

// Only the SCIP 1.1 switch reply "0" goes without a sum, and it carries no data lines
// (fuzz/laser/regressions/scip_codec/unsummed-one-char-status-with-data).
TEST(ScipCodecReply, AcceptsAnUnsummedStatusOnlyForTheScip11Switch) {
  const auto switched = ScipCodec::parse_reply("SCIP2.0\n0\n\n");
  ASSERT_TRUE(switched.has_value());
  EXPECT_EQ(switched.value().status, "0");
  for (const char* block :
       {"GD0000000100\n\xca\n00000\n0?X0O@6\n\n", "BM\nx\n\n", "SCIP2.0\n0\n00000\n\n"}) {
    const auto reply = ScipCodec::parse_reply(block);
    ASSERT_FALSE(reply.has_value()) << block;
    EXPECT_EQ(reply.error().kind, ScipFailureKind::kMalformedLine);
  }
}

TEST(ScipCodecReply, RejectsABadTimestamp) {
  const auto reply = ScipCodec::parse_reply("GD0000000100\n00P\n000@\n\n");  // 3-char stamp
  ASSERT_TRUE(reply.has_value());
  const auto scan = ScipCodec::decode_scan(reply.value(), ScanEncoding::kThreeChar);
  ASSERT_FALSE(scan.has_value());
  EXPECT_EQ(scan.error().kind, ScipFailureKind::kBadTimestamp);
}

TEST(ScipCodecReply, RejectsAnOverlongDataLine) {
  std::string line(65, '0');
  line.push_back(ScipCodec::checksum(line));
  const auto reply = ScipCodec::parse_reply("GD0000000100\n00P\n00000\n" + line + "\n\n");
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().kind, ScipFailureKind::kMalformedLine);
}

TEST(ScipCodecKeyValue, RoundTripsAndParsesPpLines) {
  const std::vector<std::pair<std::string, std::string>> fields{
      {"MODL", "UST-10LX"}, {"DMIN", "20"}, {"AFRT", "540"}};
  const std::string block = ScipCodec::encode_key_value_reply("PP", "00", fields);
  EXPECT_EQ(block.substr(0, 7), "PP\n00P\n");
  EXPECT_NE(block.find("AFRT:540;0\n"), std::string::npos);
  const auto reply = ScipCodec::parse_reply(block, ScipLineFormat::kKeyValue);
  ASSERT_TRUE(reply.has_value()) << describe(reply.error());
  const auto values = ScipCodec::parse_key_values(reply.value());
  ASSERT_TRUE(values.has_value());
  EXPECT_EQ(values.value().at("MODL"), "UST-10LX");
  EXPECT_EQ(values.value().at("DMIN"), "20");
}

TEST(ScipCodecKeyValue, RejectsALineWithoutSemicolonOrKey) {
  const auto no_semicolon =
      ScipCodec::parse_reply("PP\n00P\nDMIN:237\n\n", ScipLineFormat::kKeyValue);
  ASSERT_FALSE(no_semicolon.has_value());
  EXPECT_EQ(no_semicolon.error().kind, ScipFailureKind::kBadKeyValue);

  const std::string content = "NOKEY";
  const std::string line = content + ";" + ScipCodec::checksum(content);
  const auto reply = ScipCodec::parse_reply("PP\n00P\n" + line + "\n\n", ScipLineFormat::kKeyValue);
  ASSERT_TRUE(reply.has_value());
  const auto values = ScipCodec::parse_key_values(reply.value());
  ASSERT_FALSE(values.has_value());
  EXPECT_EQ(values.error().kind, ScipFailureKind::kBadKeyValue);
}

TEST(ScipCodecStatus, DescribesStatusCodes) {
  EXPECT_EQ(ScipCodec::describe_status("MD", "04"), "end step is out of range");
  EXPECT_EQ(ScipCodec::describe_status("GD", "10"), "laser is off");
  EXPECT_EQ(ScipCodec::describe_status("BM", "02"), "laser is already on");
  EXPECT_EQ(ScipCodec::describe_status("XX", "0E"), "undefined command 2");
  EXPECT_NE(ScipCodec::describe_status("MD", "60").find("hardware"), std::string::npos);
}

TEST(ScipCodecTime, DecodesATm1Reply) {
  const std::string block = ScipCodec::encode_time_reply("TM1", 16000000);
  EXPECT_EQ(block, "TM1\n00P\nm2@0" + std::string(1, ScipCodec::checksum("m2@0")) + "\n\n");
  const auto time = ScipCodec::decode_time_reply(ScipCodec::parse_reply(block).value());
  ASSERT_TRUE(time.has_value());
  EXPECT_EQ(time.value(), 16000000U);
  const auto refused = ScipCodec::decode_time_reply(ScipCodec::parse_reply("TM1\n04T\n\n").value());
  EXPECT_FALSE(refused.has_value());
  const auto short_time =
      ScipCodec::decode_time_reply(ScipCodec::parse_reply("TM1\n00P\n000@\n\n").value());
  ASSERT_FALSE(short_time.has_value());
  EXPECT_EQ(short_time.error().kind, ScipFailureKind::kBadTimestamp);
  EXPECT_EQ(ScipCodec::describe_status("TM", "04"), "adjust mode is off when requested for time");
}

// fuzz/laser/regressions/scip_codec/semicolon-in-command-symbol
TEST(ScipCodecCommand, ParsesOnlyMeasurementSymbols) {
  EXPECT_FALSE(ScipCodec::parse_scan_command("\x90;0000000100").has_value());
  EXPECT_FALSE(ScipCodec::parse_scan_command("XD0000108001000").has_value());
  EXPECT_TRUE(ScipCodec::parse_scan_command("GS0000108001").has_value());
  EXPECT_TRUE(ScipCodec::parse_scan_command("ME0000108001000").has_value());
}

TEST(ScipCodecCommand, RejectsSignsInNumericFields) {
  EXPECT_FALSE(ScipCodec::parse_scan_command("MD-00110800100").has_value());
  EXPECT_FALSE(ScipCodec::parse_scan_command("GD+001108001").has_value());
}

TEST(ScipCodecCommand, SaysWhyALineIsNoMeasurementCommand) {
  const auto short_md = ScipCodec::parse_scan_command("MD00100750");
  ASSERT_FALSE(short_md.has_value());
  EXPECT_EQ(short_md.error().kind, ScipFailureKind::kMalformedLine);
  EXPECT_EQ(short_md.error().line_index, 0U);
  EXPECT_EQ(describe(short_md.error()),
            "malformed_line at line 0: command 'MD00100750' has 8 parameter digits, not 13");
  const auto vv = ScipCodec::parse_scan_command("VV");
  ASSERT_FALSE(vv.has_value());
  EXPECT_NE(vv.error().detail.find("not a measurement command"), std::string::npos);
  const auto signed_step = ScipCodec::parse_scan_command("GD+001108001");
  ASSERT_FALSE(signed_step.has_value());
  EXPECT_NE(signed_step.error().detail.find("not decimal"), std::string::npos);
}

std::vector<std::string> frame_blocks(ScipReplyFramer& framer, const std::string& bytes,
                                      std::size_t chunk) {
  std::vector<std::string> blocks;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    framer.feed(std::string_view(bytes).substr(at, chunk));
    while (auto block = framer.next_block()) blocks.push_back(*block);
  }
  return blocks;
}

TEST(ScipReplyFramer, CutsBlocksWhateverTheChunking) {
  const std::string stream = std::string("BM\n00P\n\n") + kTwoStepGd + "QT\n00P\n\n";
  for (std::size_t chunk : {std::size_t{1}, std::size_t{2}, std::size_t{5}, stream.size()}) {
    ScipReplyFramer framer;
    const auto blocks = frame_blocks(framer, stream, chunk);
    ASSERT_EQ(blocks.size(), 3U) << chunk;
    EXPECT_EQ(blocks[0], "BM\n00P\n\n");
    EXPECT_EQ(blocks[1], kTwoStepGd);
    EXPECT_EQ(blocks[2], "QT\n00P\n\n");
    EXPECT_EQ(framer.buffered_bytes(), 0U);
  }
}

TEST(ScipReplyFramer, RefusesToGrowWithoutABlankLine) {
  ScipReplyFramer framer(100);
  const auto blocks = frame_blocks(framer, std::string(150, 'x') + "\n\n", 10);
  EXPECT_TRUE(blocks.empty());
  EXPECT_TRUE(framer.overflowed());
  EXPECT_EQ(framer.buffered_bytes(), 0U);
  framer.clear();
  EXPECT_FALSE(framer.overflowed());
  EXPECT_EQ(frame_blocks(framer, "BM\n00P\n\n", 3).size(), 1U);
}

TEST(SensorClockEstimator, TakesTheOffsetFromTheShortestRoundTrip) {
  SensorClockEstimator clock;
  clock.begin_exchange();
  // Truth: host = 1e12 + s. A slow round trip first, then a fast one.
  clock.add_time_sample(1e12 + 1000.0, 1e12 + 1020.0, 1015);  // 20 ms, reading late in it
  clock.add_time_sample(1e12 + 2000.0, 1e12 + 2000.4, 2000);  // 0.4 ms
  ASSERT_TRUE(clock.end_exchange());
  const auto m = clock.mapping();
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->offset_ms, 1e12, 1.0);
  EXPECT_EQ(m->drift_ppm, 0.0);
  EXPECT_NEAR(*clock.last_round_trip_ms(), 0.4, 1e-3);
}

TEST(SensorClockEstimator, UnwrapsTheTwentyFourBitClock) {
  SensorClockEstimator clock;
  EXPECT_EQ(clock.unwrap(kScipTimestampModulus - 10), kScipTimestampModulus - 10);
  EXPECT_EQ(clock.unwrap(15), std::int64_t{kScipTimestampModulus} + 15);
  EXPECT_EQ(clock.unwrap(10), std::int64_t{kScipTimestampModulus} + 10);          // small step back
  EXPECT_EQ(clock.unwrap(kScipTimestampModulus - 1), kScipTimestampModulus - 1);  // 11 back
  EXPECT_EQ(clock.unwrap(100), std::int64_t{kScipTimestampModulus} + 100);        // forward again
}

// Two minutes of scans from a sensor whose clock runs 50 ppm fast, received after the scan's
// 25 ms plus a random latency of 0.2..5 ms: the lower envelope recovers the rate.
TEST(SensorClockEstimator, RefinesTheRateFromTheScansLowerEnvelope) {
  const double drift = 50e-6;
  const double host_at_zero = 1.7e12;
  const double start_ms = 12345678.0;
  auto sensor_at = [&](double host_ms) {
    return start_ms + (host_ms - host_at_zero) * (1 + drift);
  };
  std::mt19937 random(7);
  std::uniform_real_distribution<double> latency(0.2, 5.0);

  SensorClockEstimator clock;
  clock.begin_exchange();
  for (int i = 0; i < 10; ++i) {
    const double sent = host_at_zero + 10.0 + i;
    const double rtt = 0.1 + latency(random) / 10.0;
    const auto reading = static_cast<std::uint32_t>(std::floor(sensor_at(sent + rtt / 2)));
    clock.add_time_sample(sent, sent + rtt, reading);
  }
  ASSERT_TRUE(clock.end_exchange());
  double worst_ms = 0.0;       // over the whole run, the first minute at rate 0 included
  double worst_late_ms = 0.0;  // over the last 10 s, with the rate refined
  for (int k = 1; k <= 120 * 40; ++k) {
    const double step0_host = host_at_zero + 25.0 * k;
    const auto raw = static_cast<std::uint32_t>(std::floor(sensor_at(step0_host)));
    const std::int64_t s = clock.unwrap(raw);
    clock.add_scan(s, step0_host + 25.0 + latency(random));
    // The truth for the reported (truncated) stamp: when the clock read exactly s.
    const double truth = host_at_zero + (static_cast<double>(s) - start_ms) / (1 + drift);
    const double error = std::abs(clock.mapping()->host_ms(static_cast<double>(s)) - truth);
    worst_ms = std::max(worst_ms, error);
    if (k > 110 * 40) worst_late_ms = std::max(worst_late_ms, error);
  }
  const auto m = clock.mapping();
  // Host per sensor ms: a fast sensor clock maps with a negative drift.
  EXPECT_NEAR(m->drift_ppm, -50.0, 12.0);
  EXPECT_LT(worst_ms, 4.0);  // 50 ppm over the minute before the envelope is long enough
  EXPECT_LT(worst_late_ms, 1.5);
  std::printf("synthetic 120 s at +50 ppm: drift %.1f ppm, worst %.2f ms, last 10 s %.2f ms\n",
              m->drift_ppm, worst_ms, worst_late_ms);
}

TEST(SensorClockEstimator, ARepeatedExchangeGivesTheRateAndAJumpStartsAgain) {
  SensorClockEstimator clock;
  clock.begin_exchange();
  clock.add_time_sample(1e6, 1e6 + 0.2, 0);
  ASSERT_TRUE(clock.end_exchange());
  // 100 s later by the host the sensor read 100 ms less: it runs 1000 ppm slow... too much to
  // be a crystal, ignored; 10 ms less is 100 ppm: taken.
  clock.begin_exchange();
  clock.add_time_sample(1e6 + 100000.0, 1e6 + 100000.2, 99990);
  ASSERT_TRUE(clock.end_exchange());
  EXPECT_NEAR(clock.mapping()->drift_ppm, 100.0, 2.0);
  // A reboot: the clock starts again near 0, far from the prediction.
  clock.begin_exchange();
  clock.add_time_sample(1e6 + 200000.0, 1e6 + 200000.2, 5);
  ASSERT_TRUE(clock.end_exchange());
  EXPECT_EQ(clock.mapping()->drift_ppm, 0.0);
  EXPECT_NEAR(clock.mapping()->host_ms(5.5), 1e6 + 200000.1, 0.01);
}

}  // namespace
}  // namespace relay::laser

#include "relay/can/slcan_codec.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <optional>
#include <stdexcept>
#include <string>

#include "can_frame_builders.hpp"
#include "relay/can/slcan_receiver.hpp"

namespace relay::can::slcan {
namespace {

using test::data_frame;
using test::remote_frame;

// The class of the error a result holds, nullopt for a value: comparing it fails cleanly for a
// line that decodes, where reading error() would be a bug of the test.
template <typename T>
std::optional<DecodeError> error_code(const Expected<T, SlcanError>& result) {
  if (result) return std::nullopt;
  return result.error().code;
}

TEST(SlcanEncode, StandardDataFrameIsByteExact) {
  const auto frame = data_frame(0x601, {0x2B, 0x40, 0x60, 0x00, 0x06, 0x00, 0x00, 0x00});
  EXPECT_EQ(encode_frame(frame), "t60182B40600006000000\r");
}

TEST(SlcanEncode, ExtendedDataFrameUsesEightIdDigits) {
  EXPECT_EQ(encode_frame(data_frame(0x1ABCDEF, {0xAA, 0x0B}, true)), "T01ABCDEF2AA0B\r");
}

TEST(SlcanEncode, RemoteFramesCarryDlcButNoData) {
  EXPECT_EQ(encode_frame(remote_frame(0x701, 1, false)), "r7011\r");
  EXPECT_EQ(encode_frame(remote_frame(0x1FFFFFFF, 8, true)), "R1FFFFFFF8\r");
}

TEST(SlcanEncode, EmptyDataFrame) {
  EXPECT_EQ(encode_frame(data_frame(0x000, {})), "t0000\r");
}

TEST(SlcanEncode, TimestampSuffixIsFourUppercaseHexDigits) {
  EXPECT_EQ(encode_frame(data_frame(0x181, {0x01}), 0xEA5F), "t181101EA5F\r");
}

TEST(SlcanEncode, OutOfRangeFramesAreRejected) {
  EXPECT_THROW(encode_frame(data_frame(0x800, {})), std::invalid_argument);
  EXPECT_THROW(encode_frame(data_frame(0x20000000, {}, true)), std::invalid_argument);
  CanFrame too_long = data_frame(0x100, {});
  too_long.dlc = 9;
  EXPECT_THROW(encode_frame(too_long), std::invalid_argument);
  EXPECT_FALSE(is_encodable(too_long));
}

TEST(SlcanDecode, RoundTripsEveryFrameKind) {
  const CanFrame frames[] = {
      data_frame(0x601, {0x40, 0x41, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}),
      data_frame(0x7FF, {}),
      data_frame(0x0, {0xFF}, true),
      data_frame(0x1FFFFFFF, {1, 2, 3, 4, 5, 6, 7, 8}, true),
      remote_frame(0x123, 8, false),
      remote_frame(0x12345, 0, true),
  };
  for (const auto& frame : frames) {
    const std::string line = encode_frame(frame);
    const auto decoded = decode_frame(line);
    ASSERT_TRUE(decoded.has_value()) << describe(decoded.error(), line);
    EXPECT_EQ(decoded->frame, frame) << line;
    EXPECT_FALSE(decoded->timestamp_ms.has_value());
    EXPECT_EQ(encode_frame(decoded->frame), line);

    const std::string stamped = encode_frame(frame, 0x1234);
    const auto decoded_stamped = decode_frame(stamped);
    ASSERT_TRUE(decoded_stamped.has_value()) << describe(decoded_stamped.error(), stamped);
    EXPECT_EQ(decoded_stamped->frame, frame);
    EXPECT_EQ(decoded_stamped->timestamp_ms, 0x1234);
  }
}

TEST(SlcanDecode, AcceptsLowercaseHex) {
  const auto decoded = decode_frame("t5812ab4c");
  ASSERT_TRUE(decoded.has_value());
  EXPECT_EQ(decoded->frame, data_frame(0x581, {0xAB, 0x4C}));
}

TEST(SlcanDecode, TimestampModeIsEnforced) {
  EXPECT_EQ(error_code(decode_frame("t1811010001", TimestampMode::kAbsent)),
            DecodeError::kLengthMismatch);
  EXPECT_EQ(error_code(decode_frame("t18110", TimestampMode::kRequired)),
            DecodeError::kLengthMismatch);
  EXPECT_TRUE(decode_frame("t1811010001", TimestampMode::kRequired).has_value());
}

struct BadLine {
  std::string line;
  DecodeError error;
  std::size_t offset;
};

class SlcanDecodeErrors : public ::testing::TestWithParam<BadLine> {};

TEST_P(SlcanDecodeErrors, ReportsTheErrorClassAndOffset) {
  const auto& bad = GetParam();
  const auto decoded = decode_frame(bad.line);
  ASSERT_FALSE(decoded.has_value());
  EXPECT_EQ(decoded.error().code, bad.error) << describe(decoded.error(), bad.line);
  EXPECT_EQ(decoded.error().offset, bad.offset) << describe(decoded.error(), bad.line);
}

INSTANTIATE_TEST_SUITE_P(
    EveryClass, SlcanDecodeErrors,
    ::testing::Values(BadLine{"", DecodeError::kEmptyLine, 0},
                      BadLine{"x1230", DecodeError::kUnknownCommand, 0},
                      BadLine{"t12G0", DecodeError::kBadHex, 3},    // id digit
                      BadLine{"t123X", DecodeError::kBadHex, 4},    // dlc digit
                      BadLine{"t12310Z", DecodeError::kBadHex, 6},  // data digit
                      BadLine{"t12310A1G2", DecodeError::kLengthMismatch, 7},
                      BadLine{"t1231ZZZZ00", DecodeError::kBadHex, 5},   // timestamp digit
                      BadLine{"t800", DecodeError::kLengthMismatch, 4},  // header cut short
                      BadLine{"t8000", DecodeError::kIdOutOfRange, 1},
                      BadLine{"TFFFFFFFF0", DecodeError::kIdOutOfRange, 1},
                      BadLine{"t1239", DecodeError::kDlcTooLarge, 4},
                      BadLine{"r123F", DecodeError::kDlcTooLarge, 4},
                      BadLine{"t1232AA", DecodeError::kLengthMismatch, 7},    // missing byte
                      BadLine{"t1231AABB", DecodeError::kLengthMismatch, 7},  // one byte too many
                      BadLine{"r1232AA", DecodeError::kLengthMismatch, 5}));  // remote with data

TEST(SlcanDescribe, NamesTheErrorOffsetAndEscapedLine) {
  const std::string line = "t12G0\r";
  const auto decoded = decode_frame(line);
  EXPECT_EQ(describe(decoded.error(), line), "bad hex digit at offset 3 in line \"t12G0\\r\"");
}

TEST(SlcanBitrate, TableMatchesLawicelS0ToS8) {
  EXPECT_EQ(bitrate_command(10'000), "S0\r");
  EXPECT_EQ(bitrate_command(125'000), "S4\r");
  EXPECT_EQ(bitrate_command(500'000), "S6\r");
  EXPECT_EQ(bitrate_command(1'000'000), "S8\r");
  EXPECT_EQ(bitrate_index(800'000), 7);
  EXPECT_FALSE(bitrate_index(83'333).has_value());
  EXPECT_THROW(bitrate_command(83'333), std::invalid_argument);
}

TEST(SlcanCommands, HostSideCommandText) {
  EXPECT_EQ(kOpenCommand, "O\r");
  EXPECT_EQ(kCloseCommand, "C\r");
  EXPECT_EQ(timestamps_command(false), "Z0\r");
  EXPECT_EQ(timestamps_command(true), "Z1\r");
  EXPECT_EQ(transmit_ack_reply(false), "z\r");
  EXPECT_EQ(transmit_ack_reply(true), "Z\r");
  EXPECT_EQ(version_reply(0x10, 0x13), "V1013\r");
  EXPECT_EQ(serial_number_reply("A123"), "NA123\r");
  EXPECT_EQ(status_flags_reply(0x0C), "F0C\r");
}

TEST(SlcanLineSplitter, ReassemblesLinesAcrossChunksAndSplitsOnBell) {
  LineSplitter splitter;
  EXPECT_TRUE(splitter.feed("t58").empty());
  EXPECT_EQ(splitter.pending(), "t58");
  const auto lines = splitter.feed("10\r\r\az\rt1");
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], (Line{"t5810", '\r', false}));
  EXPECT_EQ(lines[1], (Line{"", '\r', false}));
  EXPECT_EQ(lines[2], (Line{"", '\a', false}));
  EXPECT_EQ(lines[3], (Line{"z", '\r', false}));
  EXPECT_EQ(splitter.pending(), "t1");
}

TEST(SlcanLineSplitter, LongestValidLineIsNotFlagged) {
  CanFrame frame = data_frame(0x1FFFFFFF, {1, 2, 3, 4, 5, 6, 7, 8}, true);
  const std::string line = encode_frame(frame, 0xEA5F);
  ASSERT_EQ(line.size(), kMaxLineLength + 1);  // plus '\r'
  LineSplitter splitter;
  const auto lines = splitter.feed(line);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_FALSE(lines[0].too_long);
  const auto reply = parse_adapter_reply(lines[0]);
  ASSERT_TRUE(reply.has_value()) << describe(reply.error(), lines[0].text);
  EXPECT_EQ(reply->frame.frame, frame);
}

TEST(SlcanLineSplitter, FlagsOverlongLinesAndRecovers) {
  LineSplitter splitter;
  const auto lines = splitter.feed(std::string(100, '1') + "\rO\r");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_TRUE(lines[0].too_long);
  EXPECT_EQ(lines[0].text.size(), kMaxLineLength);
  EXPECT_EQ(lines[1], (Line{"O", '\r', false}));
  EXPECT_EQ(error_code(parse_adapter_reply(lines[0])), DecodeError::kLineTooLong);
}

TEST(SlcanAdapterReply, ClassifiesEveryReply) {
  using Kind = AdapterReply::Kind;
  EXPECT_EQ(parse_adapter_reply(Line{"", '\r'})->kind, Kind::kOk);
  EXPECT_EQ(parse_adapter_reply(Line{"", '\a'})->kind, Kind::kError);
  EXPECT_EQ(parse_adapter_reply(Line{"z", '\r'})->kind, Kind::kTransmitAck);
  EXPECT_EQ(parse_adapter_reply(Line{"Z", '\r'})->kind, Kind::kTransmitAck);

  const Line version{"V1013", '\r'};
  const auto v = parse_adapter_reply(version);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->kind, Kind::kVersion);
  EXPECT_EQ(v->text, "1013");

  const Line serial{"NA123", '\r'};
  const auto n = parse_adapter_reply(serial);
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->kind, Kind::kSerialNumber);
  EXPECT_EQ(n->text, "A123");

  const auto f = parse_adapter_reply(Line{"F8C", '\r'});
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->kind, Kind::kStatusFlags);
  EXPECT_EQ(f->status_flags, 0x8C);

  const auto frame =
      parse_adapter_reply(Line{"t5818"
                               "4B41600037020000"
                               "03E8",
                               '\r'});
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->kind, Kind::kFrame);
  EXPECT_EQ(frame->frame.frame, data_frame(0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0}));
  EXPECT_EQ(frame->frame.timestamp_ms, 1000);
}

TEST(SlcanAdapterReply, RejectsMalformedReplies) {
  EXPECT_EQ(error_code(parse_adapter_reply(Line{"q", '\r'})), DecodeError::kUnknownCommand);
  EXPECT_EQ(error_code(parse_adapter_reply(Line{"junk", '\a'})), DecodeError::kUnknownCommand);
  EXPECT_EQ(error_code(parse_adapter_reply(Line{"zz", '\r'})), DecodeError::kBadArgument);
  EXPECT_EQ(error_code(parse_adapter_reply(Line{"V10", '\r'})), DecodeError::kLengthMismatch);
  EXPECT_EQ(error_code(parse_adapter_reply(Line{"FG0", '\r'})), DecodeError::kBadHex);
  EXPECT_EQ(error_code(parse_adapter_reply(Line{"t5819", '\r'})), DecodeError::kDlcTooLarge);
}

TEST(SlcanReceiver, RepliesCompleteTheSentLinesInOrderAroundReceivedFrames) {
  using Kind = ReceiverEvent::Kind;
  Receiver receiver;
  receiver.expect_reply("t6010\r");
  receiver.expect_reply("O\r");
  auto events = receiver.feed("t58");
  EXPECT_TRUE(events.empty());
  events = receiver.feed("10\rz\r\a\r");
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].kind, Kind::kFrame);
  EXPECT_EQ(events[0].frame, data_frame(0x581, {}));
  EXPECT_EQ(events[1].kind, Kind::kAccepted);
  EXPECT_EQ(events[1].line, "t6010\r");
  EXPECT_EQ(events[1].reply_kind, AdapterReply::Kind::kTransmitAck);
  EXPECT_EQ(events[2].kind, Kind::kRejected);
  EXPECT_EQ(events[2].line, "O\r");
  EXPECT_EQ(events[3].kind, Kind::kUnsolicitedReply);
  EXPECT_TRUE(receiver.awaiting().empty());
}

// Found by fuzz_slcan_stream (regressions/slcan_stream/bel_after_*): the BEL after stray
// characters was lost, and the next reply was attributed to the line the BEL had rejected.
TEST(SlcanReceiver, BelAfterStrayCharactersOrAnOverlongLineIsStillOneRejection) {
  using Kind = ReceiverEvent::Kind;
  Receiver receiver;
  receiver.expect_reply("t6010\r");
  receiver.expect_reply("t6020\r");
  receiver.expect_reply("t6030\r");
  const auto events = receiver.feed("q\a" + std::string(40, '1') + "\az\r");
  ASSERT_EQ(events.size(), 5u);
  EXPECT_EQ(events[0].kind, Kind::kMalformed);
  EXPECT_NE(events[0].description.find("unknown command"), std::string::npos);
  EXPECT_EQ(events[1].kind, Kind::kRejected);
  EXPECT_EQ(events[1].line, "t6010\r");
  EXPECT_EQ(events[2].kind, Kind::kMalformed);
  EXPECT_NE(events[2].description.find("line too long"), std::string::npos);
  EXPECT_EQ(events[3].kind, Kind::kRejected);
  EXPECT_EQ(events[3].line, "t6020\r");
  EXPECT_EQ(events[4].kind, Kind::kAccepted);
  EXPECT_EQ(events[4].line, "t6030\r");

  // With nothing awaited the BEL is an unsolicited error, not silently dropped.
  EXPECT_EQ(receiver.feed("z\a").back().kind, Kind::kUnsolicitedError);
}

TEST(SlcanReceiver, GivingUpAndResetForgetTheAwaitedLines) {
  Receiver receiver;
  receiver.expect_reply("V\r");
  receiver.expect_reply("N\r");
  EXPECT_EQ(receiver.take_awaiting(), (std::deque<std::string>{"V\r", "N\r"}));
  EXPECT_EQ(receiver.feed("V1013\r").front().kind, ReceiverEvent::Kind::kUnsolicitedReply);
  receiver.expect_reply("F\r");
  receiver.feed("F0");
  receiver.reset();
  EXPECT_TRUE(receiver.awaiting().empty());
  EXPECT_TRUE(receiver.pending().empty());
}

TEST(SlcanAdapterCommand, ParsesEveryHostCommand) {
  using Kind = AdapterCommand::Kind;
  EXPECT_EQ(parse_adapter_command("O")->kind, Kind::kOpen);
  EXPECT_EQ(parse_adapter_command("O\r")->kind, Kind::kOpen);
  EXPECT_EQ(parse_adapter_command("L")->kind, Kind::kListenOnly);
  EXPECT_EQ(parse_adapter_command("C")->kind, Kind::kClose);
  EXPECT_EQ(parse_adapter_command("V")->kind, Kind::kVersion);
  EXPECT_EQ(parse_adapter_command("N")->kind, Kind::kSerialNumber);
  EXPECT_EQ(parse_adapter_command("F")->kind, Kind::kStatusFlags);
  for (std::size_t i = 0; i < kBitratesBps.size(); ++i) {
    const auto command = parse_adapter_command(bitrate_command(kBitratesBps[i]));
    ASSERT_TRUE(command.has_value());
    EXPECT_EQ(command->kind, Kind::kSetBitrate);
    EXPECT_EQ(command->bitrate_bps, kBitratesBps[i]);
  }
  const auto z1 = parse_adapter_command("Z1");
  ASSERT_TRUE(z1.has_value());
  EXPECT_EQ(z1->kind, Kind::kTimestamps);
  EXPECT_TRUE(z1->timestamps_enabled);
  EXPECT_FALSE(parse_adapter_command("Z0")->timestamps_enabled);

  const auto frame = data_frame(0x605, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0});
  const auto transmit = parse_adapter_command(encode_frame(frame));
  ASSERT_TRUE(transmit.has_value());
  EXPECT_EQ(transmit->kind, Kind::kTransmit);
  EXPECT_EQ(transmit->frame, frame);
}

TEST(SlcanAdapterCommand, RejectsBadCommands) {
  EXPECT_EQ(error_code(parse_adapter_command("")), DecodeError::kEmptyLine);
  EXPECT_EQ(error_code(parse_adapter_command("Q")), DecodeError::kUnknownCommand);
  EXPECT_EQ(error_code(parse_adapter_command("S9")), DecodeError::kBadArgument);
  EXPECT_EQ(error_code(parse_adapter_command("S")), DecodeError::kBadArgument);
  EXPECT_EQ(error_code(parse_adapter_command("Z2")), DecodeError::kBadArgument);
  EXPECT_EQ(error_code(parse_adapter_command("Ox")), DecodeError::kBadArgument);
  // Hosts never send timestamps: the extra digits are a length error here.
  EXPECT_EQ(error_code(parse_adapter_command("t1811010001")), DecodeError::kLengthMismatch);
  EXPECT_EQ(error_code(parse_adapter_command("t8000")), DecodeError::kIdOutOfRange);
}

}  // namespace
}  // namespace relay::can::slcan

// The stream decoders: any chunking gives the same messages, malformed and truncated input is
// reported and skipped, memory stays bounded.
#include "relay/firmata/stream_decoder.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "firmata_test_support.hpp"
#include "relay/firmata/frame_splitter.hpp"

namespace relay::firmata {
namespace {

using test::decode_all;
using test::decode_in_chunks;
using test::same_results;

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes all;
  for (const Bytes& part : parts) all.insert(all.end(), part.begin(), part.end());
  return all;
}

// What a board sends through a bring-up, with noise: stray bytes, a cut message, an unknown
// sysex, a string.
Bytes board_stream() {
  return concat({
      {0x01, 0x02},                                 // noise before the announcement
      encode_board_message(ProtocolVersion{2, 5}),  //
      encode_board_message(FirmwareReport{2, 5, "StandardFirmata"}),
      {0xE3, 0x5A},  // cut short by the next message
      encode_board_message(CapabilityResponse{
          {PinCapability{}, PinCapability{{{PinMode::kServo, 14}, {PinMode::kOutput, 1}}}}}),
      encode_board_message(AnalogMappingResponse{{0x7F, 0x00}}),
      {0xF0, 0x77, 0x01, 0xF7},  // unknown sysex, passed on
      encode_board_message(StringData{"Unknown pin mode"}),
      {0xF7},  // stray END_SYSEX
      encode_board_message(PinStateResponse{1, PinMode::kServo, 90}),
      encode_board_message(AnalogReport{0, 512}),
  });
}

Bytes host_stream() {
  return concat({
      encode_host_message(ReportVersionQuery{}),
      encode_host_message(FirmwareQuery{}),
      encode_host_message(CapabilityQuery{}),
      {0x42},  // stray
      encode_host_message(ServoConfig{9, 544, 2400}),
      encode_host_message(SetPinMode{9, PinMode::kServo}),
      {0xF0, 0x70, 0x09},  // a SERVO_CONFIG cut short
      encode_host_message(AnalogWrite{9, 90}),
      encode_host_message(analog_write(16, 45)),
      encode_host_message(SetDigitalPinValue{7, true}),
      encode_host_message(SystemReset{}),
  });
}

template <typename Decoder>
void expect_chunking_does_not_matter(const Bytes& stream) {
  const auto whole = decode_all<Decoder>(stream);
  // Every split into two and into three pieces, one byte at a time, and random chunkings.
  for (std::size_t i = 0; i <= stream.size(); ++i) {
    ASSERT_TRUE(same_results(decode_in_chunks<Decoder>(stream, {i}), whole)) << "cut at " << i;
    for (std::size_t j = i; j <= stream.size(); ++j) {
      ASSERT_TRUE(same_results(decode_in_chunks<Decoder>(stream, {i, j}), whole))
          << "cuts at " << i << ", " << j;
    }
  }
  std::vector<std::size_t> every_byte;
  for (std::size_t i = 1; i < stream.size(); ++i) every_byte.push_back(i);
  ASSERT_TRUE(same_results(decode_in_chunks<Decoder>(stream, every_byte), whole));
  std::mt19937 random(7);
  for (int round = 0; round < 200; ++round) {
    std::vector<std::size_t> cuts;
    for (std::size_t at = 0; at < stream.size();) {
      at += 1 + random() % 9;
      if (at < stream.size()) cuts.push_back(at);
    }
    ASSERT_TRUE(same_results(decode_in_chunks<Decoder>(stream, cuts), whole)) << round;
  }
}

TEST(FirmataStreamDecoder, BoardStreamDecodesInStreamOrder) {
  const auto results = decode_all<BoardStreamDecoder>(board_stream());
  ASSERT_EQ(results.size(), 11u);
  EXPECT_EQ(results[0].error().code, DecodeErrorCode::kStrayData);
  EXPECT_EQ(results[0].error().length, 2u);
  EXPECT_EQ(*results[1], BoardMessage(ProtocolVersion{2, 5}));
  EXPECT_EQ(std::get<FirmwareReport>(*results[2]).name, "StandardFirmata");
  EXPECT_EQ(results[3].error().code, DecodeErrorCode::kTruncatedMessage);
  EXPECT_EQ(results[3].error().command, 0xE3);
  EXPECT_EQ(results[3].error().length, 1u);
  EXPECT_TRUE(std::get<CapabilityResponse>(*results[4]).supports(1, PinMode::kServo));
  EXPECT_EQ(std::get<AnalogMappingResponse>(*results[5]).channel_of_pin(1), 0);
  EXPECT_EQ(*results[6], BoardMessage(UnknownSysex{0x77, {0x01}}));
  EXPECT_EQ(*results[7], BoardMessage(StringData{"Unknown pin mode"}));
  EXPECT_EQ(results[8].error().code, DecodeErrorCode::kStrayEndSysex);
  EXPECT_EQ(*results[9], BoardMessage(PinStateResponse{1, PinMode::kServo, 90}));
  EXPECT_EQ(*results[10], BoardMessage(AnalogReport{0, 512}));
}

TEST(FirmataStreamDecoder, BoardStreamChunkingDoesNotMatter) {
  expect_chunking_does_not_matter<BoardStreamDecoder>(board_stream());
}

TEST(FirmataStreamDecoder, HostStreamDecodesInStreamOrder) {
  const auto results = decode_all<HostStreamDecoder>(host_stream());
  ASSERT_EQ(results.size(), 11u);
  EXPECT_EQ(*results[0], HostMessage(ReportVersionQuery{}));
  EXPECT_EQ(*results[1], HostMessage(FirmwareQuery{}));
  EXPECT_EQ(*results[2], HostMessage(CapabilityQuery{}));
  EXPECT_EQ(results[3].error().code, DecodeErrorCode::kStrayData);
  EXPECT_EQ(*results[4], HostMessage(ServoConfig{9, 544, 2400}));
  EXPECT_EQ(*results[5], HostMessage(SetPinMode{9, PinMode::kServo}));
  EXPECT_EQ(results[6].error().code, DecodeErrorCode::kUnterminatedSysex);
  EXPECT_EQ(results[6].error().sysex_id, kServoConfig);
  EXPECT_EQ(results[6].error().length, 1u);
  EXPECT_EQ(*results[7], HostMessage(AnalogWrite{9, 90}));
  EXPECT_EQ(*results[8], HostMessage(ExtendedAnalogWrite{16, 45}));
  EXPECT_EQ(*results[9], HostMessage(SetDigitalPinValue{7, true}));
  EXPECT_EQ(*results[10], HostMessage(SystemReset{}));
}

TEST(FirmataStreamDecoder, HostStreamChunkingDoesNotMatter) {
  expect_chunking_does_not_matter<HostStreamDecoder>(host_stream());
}

TEST(FirmataStreamDecoder, TheVersionByteMeansADifferentMessageEachWay) {
  // From the board, 0xF9 carries major and minor; from the host it is the query alone, and the
  // two bytes after it are stray (reported once the next message starts).
  const Bytes bytes = {0xF9, 0x02, 0x05, 0xF9};
  const auto board = decode_all<BoardStreamDecoder>(bytes);
  ASSERT_EQ(board.size(), 1u);
  EXPECT_EQ(*board[0], BoardMessage(ProtocolVersion{2, 5}));
  const auto host = decode_all<HostStreamDecoder>(bytes);
  ASSERT_EQ(host.size(), 3u);
  EXPECT_EQ(*host[0], HostMessage(ReportVersionQuery{}));
  EXPECT_EQ(host[1].error().code, DecodeErrorCode::kStrayData);
  EXPECT_EQ(*host[2], HostMessage(ReportVersionQuery{}));
}

TEST(FirmataStreamDecoder, ResynchronisesOnTheNextCommandByte) {
  const Bytes version = {0xF9, 0x02, 0x05};
  const struct {
    Bytes before;
    DecodeErrorCode code;
  } cases[] = {
      {{0x00, 0x11, 0x22}, DecodeErrorCode::kStrayData},
      {{0xE3}, DecodeErrorCode::kTruncatedMessage},
      {{0xF0}, DecodeErrorCode::kUnterminatedSysex},
      {{0xF0, 0x79, 0x02, 0x05, 0x53}, DecodeErrorCode::kUnterminatedSysex},
      {{0x85, 0x01, 0x02}, DecodeErrorCode::kUnknownCommand},
      {{0xF7}, DecodeErrorCode::kStrayEndSysex},
      {{0xF0, 0xF7}, DecodeErrorCode::kEmptySysex},
  };
  for (const auto& c : cases) {
    const auto results = decode_all<BoardStreamDecoder>(concat({c.before, version}));
    ASSERT_EQ(results.size(), 2u) << to_string(c.code);
    ASSERT_FALSE(results[0].has_value());
    EXPECT_EQ(results[0].error().code, c.code);
    EXPECT_FALSE(describe(results[0].error()).empty());
    EXPECT_EQ(*results[1], BoardMessage(ProtocolVersion{2, 5}));
  }
}

TEST(FirmataStreamDecoder, TruncatedInputWaitsForTheRestWithoutReporting) {
  BoardStreamDecoder decoder;
  const Bytes firmware = encode_board_message(FirmwareReport{2, 5, "StandardFirmata"});
  for (std::size_t i = 0; i + 1 < firmware.size(); ++i) {
    EXPECT_TRUE(decoder.feed(std::span(firmware).subspan(i, 1)).empty()) << i;
  }
  EXPECT_EQ(decoder.feed(std::span(firmware).last(1)).size(), 1u);
  EXPECT_EQ(decoder.buffered(), 0u);
  // reset() drops a partial message: what follows is read afresh.
  decoder.feed(std::span(firmware).first(6));
  EXPECT_GT(decoder.buffered(), 0u);
  decoder.reset();
  const auto after = decoder.feed(Bytes{0xF9, 0x02, 0x05});
  ASSERT_EQ(after.size(), 1u);
  EXPECT_TRUE(after[0].has_value());
}

TEST(FirmataStreamDecoder, AnEndlessSysexCannotGrowTheBuffer) {
  constexpr std::size_t kLimit = 16;
  BoardStreamDecoder decoder(kLimit);
  Bytes payload(kLimit, 0x41);
  // Exactly the limit is accepted.
  auto results = decoder.feed(concat({{0xF0, 0x77}, payload, {0xF7}}));
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(std::get<UnknownSysex>(*results[0]).payload.size(), kLimit);
  // One more is not: reported once, the rest dropped up to END_SYSEX.
  results = decoder.feed(Bytes{0xF0, 0x77});
  for (int i = 0; i < 10'000; ++i) {
    auto more = decoder.feed(Bytes{0x41});
    results.insert(results.end(), more.begin(), more.end());
    ASSERT_LE(decoder.buffered(), kLimit + 1);
  }
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].error().code, DecodeErrorCode::kSysexTooLong);
  EXPECT_EQ(results[0].error().sysex_id, 0x77);
  EXPECT_EQ(decoder.buffered(), 0u);
  results = decoder.feed(Bytes{0xF7, 0xF9, 0x02, 0x05});
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(*results[0], BoardMessage(ProtocolVersion{2, 5}));
}

TEST(FirmataStreamDecoder, ANoiseOnlyStreamIsStillReported) {
  BoardStreamDecoder decoder;
  const auto results = decoder.feed(Bytes(1000, 0x55));
  // Runs are reported every kMaxReportedRun bytes, so noise never goes unreported for long.
  ASSERT_EQ(results.size(), 1000 / FrameSplitter::kMaxReportedRun);
  for (const auto& result : results) {
    EXPECT_EQ(result.error().code, DecodeErrorCode::kStrayData);
    EXPECT_EQ(result.error().length, FrameSplitter::kMaxReportedRun);
  }
  const auto rest = decoder.feed(Bytes{0xF9, 0x02, 0x05});
  ASSERT_EQ(rest.size(), 2u);
  EXPECT_EQ(rest[0].error().length, 1000 % FrameSplitter::kMaxReportedRun);
  EXPECT_TRUE(rest[1].has_value());
}

TEST(FirmataFrameSplitter, FixedLengthsPerDirection) {
  EXPECT_EQ(fixed_data_length(0xF9, Direction::kToHost), 2u);
  EXPECT_EQ(fixed_data_length(0xF9, Direction::kToBoard), 0u);
  EXPECT_EQ(fixed_data_length(0xE5, Direction::kToBoard), 2u);
  EXPECT_EQ(fixed_data_length(0xC1, Direction::kToBoard), 1u);
  EXPECT_EQ(fixed_data_length(0xF0, Direction::kToHost), std::nullopt);
  EXPECT_EQ(fixed_data_length(0x85, Direction::kToHost), std::nullopt);
  EXPECT_EQ(fixed_data_length(0x12, Direction::kToHost), std::nullopt);
}

}  // namespace
}  // namespace relay::firmata

// The Firmata codec against the protocol's own bytes (firmata/protocol protocol.md and
// servos.md), written out here from the message layouts, in both directions.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "firmata_test_support.hpp"
#include "relay/firmata/board_messages.hpp"
#include "relay/firmata/host_messages.hpp"

namespace relay::firmata {
namespace {

using test::one_board_message;
using test::one_error;
using test::one_host_message;

// "StandardFirmata", each character as its LSB (7 bits) then MSB (the 8th bit, always 0 here).
const Bytes kStandardFirmataPairs = {0x53, 0x00, 0x74, 0x00, 0x61, 0x00, 0x6E, 0x00, 0x64, 0x00,
                                     0x61, 0x00, 0x72, 0x00, 0x64, 0x00, 0x46, 0x00, 0x69, 0x00,
                                     0x72, 0x00, 0x6D, 0x00, 0x61, 0x00, 0x74, 0x00, 0x61, 0x00};

Bytes firmware_reply_bytes() {
  Bytes bytes = {0xF0, 0x79, 0x02, 0x05};
  bytes.insert(bytes.end(), kStandardFirmataPairs.begin(), kStandardFirmataPairs.end());
  bytes.push_back(0xF7);
  return bytes;
}

// ---- Host -> board: encoders ------------------------------------------------------------------

TEST(FirmataHostEncoder, QueriesAreTheirSpecifiedBytes) {
  EXPECT_EQ(encode_host_message(ReportVersionQuery{}), (Bytes{0xF9}));
  EXPECT_EQ(encode_host_message(FirmwareQuery{}), (Bytes{0xF0, 0x79, 0xF7}));
  EXPECT_EQ(encode_host_message(CapabilityQuery{}), (Bytes{0xF0, 0x6B, 0xF7}));
  EXPECT_EQ(encode_host_message(AnalogMappingQuery{}), (Bytes{0xF0, 0x69, 0xF7}));
  EXPECT_EQ(encode_host_message(PinStateQuery{9}), (Bytes{0xF0, 0x6D, 0x09, 0xF7}));
}

TEST(FirmataHostEncoder, ServoConfigForPin9With544To2400Microseconds) {
  // 544 = 4 * 128 + 32, 2400 = 18 * 128 + 96: LSB then MSB of each 14-bit width.
  EXPECT_EQ(encode_host_message(ServoConfig{9, 544, 2400}),
            (Bytes{0xF0, 0x70, 0x09, 0x20, 0x04, 0x60, 0x12, 0xF7}));
}

TEST(FirmataHostEncoder, SetPinModeServoAndOutput) {
  EXPECT_EQ(encode_host_message(SetPinMode{9, PinMode::kServo}), (Bytes{0xF4, 0x09, 0x04}));
  EXPECT_EQ(encode_host_message(SetPinMode{7, PinMode::kOutput}), (Bytes{0xF4, 0x07, 0x01}));
}

TEST(FirmataHostEncoder, AnalogMessageForPin3WithValue90) {
  EXPECT_EQ(encode_host_message(AnalogWrite{3, 90}), (Bytes{0xE3, 0x5A, 0x00}));
  EXPECT_EQ(encode_host_message(AnalogWrite{15, 0x3FFF}), (Bytes{0xEF, 0x7F, 0x7F}));
}

TEST(FirmataHostEncoder, AnalogWriteBeyondPin15OrFourteenBitsIsExtendedAnalog) {
  EXPECT_EQ(analog_write(15, 90), HostMessage(AnalogWrite{15, 90}));
  EXPECT_EQ(encode_host_message(analog_write(16, 90)), (Bytes{0xF0, 0x6F, 0x10, 0x5A, 0x00, 0xF7}));
  // 20000 = 1 * 16384 + 28 * 128 + 32: three 7-bit groups, least significant first.
  EXPECT_EQ(encode_host_message(analog_write(9, 20000)),
            (Bytes{0xF0, 0x6F, 0x09, 0x20, 0x1C, 0x01, 0xF7}));
}

TEST(FirmataHostEncoder, DigitalOutputs) {
  EXPECT_EQ(encode_host_message(SetDigitalPinValue{7, true}), (Bytes{0xF5, 0x07, 0x01}));
  EXPECT_EQ(encode_host_message(SetDigitalPinValue{7, false}), (Bytes{0xF5, 0x07, 0x00}));
  // Pin 7 is bit 7 of port 0: it travels in the second data byte.
  EXPECT_EQ(encode_host_message(DigitalWrite{0, 0x80}), (Bytes{0x90, 0x00, 0x01}));
  EXPECT_EQ(encode_host_message(DigitalWrite{1, 0x05}), (Bytes{0x91, 0x05, 0x00}));
}

TEST(FirmataHostEncoder, ReportingResetAndSamplingInterval) {
  EXPECT_EQ(encode_host_message(ReportAnalog{2, true}), (Bytes{0xC2, 0x01}));
  EXPECT_EQ(encode_host_message(ReportDigital{1, false}), (Bytes{0xD1, 0x00}));
  EXPECT_EQ(encode_host_message(SystemReset{}), (Bytes{0xFF}));
  EXPECT_EQ(encode_host_message(SamplingInterval{19}), (Bytes{0xF0, 0x7A, 0x13, 0x00, 0xF7}));
}

TEST(FirmataHostEncoder, RefusesFieldsBeyondTheWire) {
  EXPECT_FALSE(is_encodable(HostMessage(AnalogWrite{16, 0})));
  EXPECT_FALSE(is_encodable(HostMessage(AnalogWrite{3, 0x4000})));
  EXPECT_FALSE(is_encodable(HostMessage(ServoConfig{128, 544, 2400})));
  EXPECT_FALSE(is_encodable(HostMessage(ServoConfig{9, 544, 0x4000})));
  EXPECT_FALSE(is_encodable(HostMessage(SetPinMode{9, static_cast<PinMode>(0x80)})));
  EXPECT_FALSE(is_encodable(HostMessage(DigitalWrite{16, 0})));
  EXPECT_FALSE(is_encodable(HostMessage(ExtendedAnalogWrite{9, 1U << 28})));
  // An "unknown" sysex with a known id would decode as something else.
  EXPECT_FALSE(is_encodable(HostMessage(UnknownSysex{kServoConfig, {}})));
  EXPECT_FALSE(is_encodable(HostMessage(UnknownSysex{0x42, {0x80}})));
  EXPECT_THROW(encode_host_message(AnalogWrite{16, 0}), std::invalid_argument);
}

// ---- Board -> host: decoders and encoders -----------------------------------------------------

TEST(FirmataBoardCodec, VersionReply) {
  const Bytes bytes = {0xF9, 0x02, 0x05};
  EXPECT_EQ(one_board_message(bytes), BoardMessage(ProtocolVersion{2, 5}));
  EXPECT_EQ(encode_board_message(ProtocolVersion{2, 5}), bytes);
}

TEST(FirmataBoardCodec, FirmwareReplyNameFromSevenBitPairs) {
  const BoardMessage message = one_board_message(firmware_reply_bytes());
  const auto* firmware = std::get_if<FirmwareReport>(&message);
  ASSERT_NE(firmware, nullptr);
  EXPECT_EQ(firmware->major, 2);
  EXPECT_EQ(firmware->minor, 5);
  EXPECT_EQ(firmware->name, "StandardFirmata");
  EXPECT_EQ(encode_board_message(*firmware), firmware_reply_bytes());
}

TEST(FirmataBoardCodec, FirmwareNameBytesBeyondSevenBitsUseTheMsb) {
  // A sketch file name in UTF-8: "é" is 0xC3 0xA9, sent as 0x43 0x01 and 0x29 0x01.
  const Bytes bytes = {0xF0, 0x79, 0x02, 0x05, 0x43, 0x01, 0x29, 0x01, 0xF7};
  EXPECT_EQ(one_board_message(bytes), BoardMessage(FirmwareReport{2, 5, "\xC3\xA9"}));
  EXPECT_EQ(encode_board_message(FirmwareReport{2, 5, "\xC3\xA9"}), bytes);
}

TEST(FirmataBoardCodec, CapabilityResponsePerPinModesAndResolutions) {
  // Pin 0: nothing (0x7F at once). Pin 1: INPUT 1, OUTPUT 1, PWM 8, SERVO 14. Pin 2: ANALOG 10.
  const Bytes bytes = {0xF0, 0x6C, 0x7F, 0x00, 0x01, 0x01, 0x01, 0x03,
                       0x08, 0x04, 0x0E, 0x7F, 0x02, 0x0A, 0x7F, 0xF7};
  const BoardMessage message = one_board_message(bytes);
  const auto* caps = std::get_if<CapabilityResponse>(&message);
  ASSERT_NE(caps, nullptr);
  ASSERT_EQ(caps->pins.size(), 3u);
  EXPECT_TRUE(caps->pins[0].modes.empty());
  EXPECT_EQ(
      caps->pins[1].modes,
      (std::vector<ModeResolution>{
          {PinMode::kInput, 1}, {PinMode::kOutput, 1}, {PinMode::kPwm, 8}, {PinMode::kServo, 14}}));
  EXPECT_TRUE(caps->supports(1, PinMode::kServo));
  EXPECT_FALSE(caps->supports(2, PinMode::kServo));
  EXPECT_TRUE(caps->supports(2, PinMode::kAnalog));
  EXPECT_FALSE(caps->supports(3, PinMode::kInput));  // beyond the last pin
  EXPECT_EQ(encode_board_message(*caps), bytes);
}

TEST(FirmataBoardCodec, AnalogMappingResponse) {
  const Bytes bytes = {0xF0, 0x6A, 0x7F, 0x7F, 0x00, 0x01, 0xF7};
  const BoardMessage message = one_board_message(bytes);
  const auto* mapping = std::get_if<AnalogMappingResponse>(&message);
  ASSERT_NE(mapping, nullptr);
  EXPECT_EQ(mapping->channels, (Bytes{0x7F, 0x7F, 0x00, 0x01}));
  EXPECT_EQ(mapping->channel_of_pin(2), 0);
  EXPECT_EQ(mapping->channel_of_pin(0), std::nullopt);
  EXPECT_EQ(mapping->channel_of_pin(9), std::nullopt);
  EXPECT_EQ(mapping->pin_of_channel(1), 3);
  EXPECT_EQ(mapping->pin_of_channel(5), std::nullopt);
  EXPECT_EQ(encode_board_message(*mapping), bytes);
}

TEST(FirmataBoardCodec, AnalogAndDigitalReports) {
  // 1023 = 7 * 128 + 127 on analog channel 0.
  EXPECT_EQ(one_board_message({0xE0, 0x7F, 0x07}), BoardMessage(AnalogReport{0, 1023}));
  // Port 2 (pins 16-23) with bits 0, 2 and 7 set: 0x85, bit 7 in the second byte.
  EXPECT_EQ(one_board_message({0x92, 0x05, 0x01}), BoardMessage(DigitalReport{2, 0x85}));
  EXPECT_EQ(encode_board_message(DigitalReport{2, 0x85}), (Bytes{0x92, 0x05, 0x01}));
}

TEST(FirmataBoardCodec, PinStateResponses) {
  EXPECT_EQ(one_board_message({0xF0, 0x6E, 0x09, 0x04, 0x5A, 0xF7}),
            BoardMessage(PinStateResponse{9, PinMode::kServo, 90}));
  // 1500 = 11 * 128 + 92.
  EXPECT_EQ(one_board_message({0xF0, 0x6E, 0x09, 0x04, 0x5C, 0x0B, 0xF7}),
            BoardMessage(PinStateResponse{9, PinMode::kServo, 1500}));
  // A pin the board does not have: the pin alone.
  EXPECT_EQ(one_board_message({0xF0, 0x6E, 0x30, 0xF7}),
            BoardMessage(PinStateResponse{0x30, std::nullopt, 0}));
  EXPECT_EQ(encode_board_message(PinStateResponse{9, PinMode::kServo, 1500}),
            (Bytes{0xF0, 0x6E, 0x09, 0x04, 0x5C, 0x0B, 0xF7}));
  EXPECT_EQ(encode_board_message(PinStateResponse{7, PinMode::kOutput, 0}),
            (Bytes{0xF0, 0x6E, 0x07, 0x01, 0x00, 0xF7}));
}

TEST(FirmataBoardCodec, StringDataAndUnknownSysex) {
  const Bytes text = {0xF0, 0x71, 0x4F, 0x00, 0x4B, 0x00, 0xF7};
  EXPECT_EQ(one_board_message(text), BoardMessage(StringData{"OK"}));
  EXPECT_EQ(encode_board_message(StringData{"OK"}), text);
  // An I2C reply (0x77) is not interpreted here, only passed on.
  EXPECT_EQ(one_board_message({0xF0, 0x77, 0x01, 0x02, 0xF7}),
            BoardMessage(UnknownSysex{0x77, {0x01, 0x02}}));
  // An extended-id sysex: id 0x00, the two id bytes in the payload.
  EXPECT_EQ(one_board_message({0xF0, 0x00, 0x01, 0x02, 0xF7}),
            BoardMessage(UnknownSysex{0x00, {0x01, 0x02}}));
}

// ---- Board side: what the host sends, decoded -----------------------------------------------

TEST(FirmataHostDecoder, DecodesTheSpecifiedBytes) {
  EXPECT_EQ(one_host_message({0xF9}), HostMessage(ReportVersionQuery{}));
  EXPECT_EQ(one_host_message({0xF0, 0x79, 0xF7}), HostMessage(FirmwareQuery{}));
  EXPECT_EQ(one_host_message({0xF0, 0x6B, 0xF7}), HostMessage(CapabilityQuery{}));
  EXPECT_EQ(one_host_message({0xF0, 0x69, 0xF7}), HostMessage(AnalogMappingQuery{}));
  EXPECT_EQ(one_host_message({0xF0, 0x70, 0x09, 0x20, 0x04, 0x60, 0x12, 0xF7}),
            HostMessage(ServoConfig{9, 544, 2400}));
  EXPECT_EQ(one_host_message({0xF4, 0x09, 0x04}), HostMessage(SetPinMode{9, PinMode::kServo}));
  EXPECT_EQ(one_host_message({0xE3, 0x5A, 0x00}), HostMessage(AnalogWrite{3, 90}));
  EXPECT_EQ(one_host_message({0xF0, 0x6F, 0x10, 0x5A, 0x00, 0xF7}),
            HostMessage(ExtendedAnalogWrite{16, 90}));
  // StandardFirmata also reads a one-group value.
  EXPECT_EQ(one_host_message({0xF0, 0x6F, 0x10, 0x5A, 0xF7}),
            HostMessage(ExtendedAnalogWrite{16, 90}));
  EXPECT_EQ(one_host_message({0xF5, 0x07, 0x01}), HostMessage(SetDigitalPinValue{7, true}));
  EXPECT_EQ(one_host_message({0x90, 0x00, 0x01}), HostMessage(DigitalWrite{0, 0x80}));
  EXPECT_EQ(one_host_message({0xC2, 0x01}), HostMessage(ReportAnalog{2, true}));
  EXPECT_EQ(one_host_message({0xFF}), HostMessage(SystemReset{}));
}

// ---- Malformed messages: each a typed error with a one-line description ------------------------

void expect_one_line(const DecodeError& error, const std::string& must_contain) {
  const std::string text = describe(error);
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  EXPECT_NE(text.find(must_contain), std::string::npos) << text;
}

TEST(FirmataBoardDecoder, MalformedRepliesAreTypedErrors) {
  const struct {
    Bytes bytes;
    std::uint8_t sysex_id;
    std::string words;
  } cases[] = {
      {{0xF0, 0x79, 0x02, 0xF7}, kReportFirmware, "without its version"},
      {{0xF0, 0x79, 0x02, 0x05, 0x53, 0xF7}, kReportFirmware, "half a 7-bit pair"},
      {{0xF0, 0x79, 0x02, 0x05, 0x53, 0x02, 0xF7}, kReportFirmware, "beyond 8 bits"},
      {{0xF0, 0x6C, 0x00, 0xF7}, kCapabilityResponse, "without its resolution"},
      {{0xF0, 0x6C, 0x00, 0x01, 0xF7}, kCapabilityResponse, "not ended by 0x7f"},
      {{0xF0, 0x6E, 0x09, 0x04, 0xF7}, kPinStateResponse, "without a state"},
      {{0xF0, 0x6E, 0xF7}, kPinStateResponse, "without a pin"},
      {{0xF0, 0x6E, 0x09, 0x04, 1, 2, 3, 4, 5, 0xF7}, kPinStateResponse, "beyond 28 bits"},
      {{0xF0, 0x71, 0x4F, 0xF7}, kStringData, "half a 7-bit pair"},
  };
  for (const auto& c : cases) {
    const DecodeError error = one_error<BoardStreamDecoder>(c.bytes);
    EXPECT_EQ(error.code, DecodeErrorCode::kMalformedMessage);
    EXPECT_EQ(error.command, kStartSysex);
    EXPECT_EQ(error.sysex_id, c.sysex_id);
    expect_one_line(error, c.words);
    expect_one_line(error, sysex_name(c.sysex_id));
  }
  const DecodeError digital = one_error<BoardStreamDecoder>({0x90, 0x00, 0x02});
  EXPECT_EQ(digital.code, DecodeErrorCode::kMalformedMessage);
  expect_one_line(digital, "DIGITAL_MESSAGE");
}

TEST(FirmataBoardDecoder, HostMessagesFromTheBoardAreUnexpected) {
  for (const Bytes& bytes : {Bytes{0xF0, 0x6B, 0xF7}, Bytes{0xF0, 0x70, 0x09, 0xF7},
                             Bytes{0xF4, 0x09, 0x04}, Bytes{0xC0, 0x01}, Bytes{0xFF}}) {
    const DecodeError error = one_error<BoardStreamDecoder>(bytes);
    EXPECT_EQ(error.code, DecodeErrorCode::kUnexpectedMessage);
    expect_one_line(error, "unexpected");
  }
}

TEST(FirmataHostDecoder, MalformedRequestsAreTypedErrors) {
  const struct {
    Bytes bytes;
    std::string words;
  } cases[] = {
      {{0xF0, 0x70, 0x09, 0x20, 0x04, 0xF7}, "two 14-bit pulse widths"},
      {{0xF0, 0x79, 0x01, 0xF7}, "with a payload"},
      {{0xF0, 0x6B, 0x01, 0xF7}, "with a payload"},
      {{0xF0, 0x6F, 0x09, 0xF7}, "without a value"},
      {{0xF0, 0x6F, 0x09, 1, 2, 3, 4, 5, 0xF7}, "beyond 28 bits"},
      {{0xF0, 0x6D, 0xF7}, "exactly one pin"},
      {{0xF5, 0x07, 0x02}, "other than 0 or 1"},
      {{0x90, 0x00, 0x7F}, "beyond its 8 pins"},
  };
  for (const auto& c : cases) {
    const DecodeError error = one_error<HostStreamDecoder>(c.bytes);
    EXPECT_EQ(error.code, DecodeErrorCode::kMalformedMessage);
    expect_one_line(error, c.words);
  }
  const DecodeError reply = one_error<HostStreamDecoder>({0xF0, 0x6C, 0x7F, 0xF7});
  EXPECT_EQ(reply.code, DecodeErrorCode::kUnexpectedMessage);
  expect_one_line(reply, "CAPABILITY_RESPONSE");
}

TEST(FirmataFrameDecoders, RejectFramesNoSplitterWouldMake) {
  // The per-frame decoders are public: a frame built by hand gets an error, never a crash.
  EXPECT_FALSE(decode_board_message(Frame{kStartSysex, {}}).has_value());
  EXPECT_FALSE(decode_board_message(Frame{kReportVersion, {0x02}}).has_value());
  EXPECT_FALSE(decode_board_message(Frame{kReportVersion, {0x82, 0x05}}).has_value());
  EXPECT_FALSE(decode_board_message(Frame{0x12, {}}).has_value());
  EXPECT_FALSE(decode_host_message(Frame{0x85, {0x01}}).has_value());
  EXPECT_FALSE(decode_host_message(Frame{kAnalogMessage, {0x01}}).has_value());
  EXPECT_FALSE(decode_host_message(Frame{kSystemReset, {0x01}}).has_value());
}

// ---- Round trips: every message kind, through the encoder and the stream decoder ---------------

TEST(FirmataRoundTrip, EveryBoardMessageKind) {
  const BoardMessage messages[] = {
      ProtocolVersion{2, 5},
      FirmwareReport{2, 5, "StandardFirmata"},
      FirmwareReport{0, 0, ""},
      CapabilityResponse{{PinCapability{}, PinCapability{{{PinMode::kServo, 14}}}}},
      CapabilityResponse{},
      AnalogMappingResponse{{0x7F, 0x00, 0x05}},
      AnalogReport{15, 0x3FFF},
      DigitalReport{15, 0xFF},
      PinStateResponse{19, PinMode::kAnalog, (1U << 28) - 1},
      PinStateResponse{100, std::nullopt, 0},
      StringData{"Unknown pin mode"},
      UnknownSysex{0x77, {0x00, 0x7F}},
  };
  for (const BoardMessage& message : messages) {
    EXPECT_EQ(one_board_message(encode_board_message(message)), message) << describe(message);
  }
}

TEST(FirmataRoundTrip, EveryHostMessageKind) {
  const HostMessage messages[] = {
      ReportVersionQuery{},
      FirmwareQuery{},
      CapabilityQuery{},
      AnalogMappingQuery{},
      PinStateQuery{127},
      SetPinMode{9, PinMode::kServo},
      SetDigitalPinValue{7, true},
      DigitalWrite{2, 0xA5},
      ServoConfig{9, 0, 0x3FFF},
      AnalogWrite{0, 0},
      ExtendedAnalogWrite{127, (1U << 28) - 1},
      ReportAnalog{5, true},
      ReportDigital{1, false},
      SamplingInterval{1000},
      SystemReset{},
      StringData{"hi"},
      UnknownSysex{0x42, {1, 2, 3}},
  };
  for (const HostMessage& message : messages) {
    EXPECT_EQ(one_host_message(encode_host_message(message)), message) << describe(message);
  }
}

}  // namespace
}  // namespace relay::firmata
